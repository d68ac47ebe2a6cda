#include "tool_common.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include <unistd.h>

#include "gflags/gflags.h"
#include "glog/logging.h"

namespace biped {
namespace tools {
namespace {

std::string& MutableToolName() {
  static std::string name = "tool";
  return name;
}

// gflags calls exit(1) on a bad flag and on --help.  While it parses, this
// atexit handler replaces that status with ours.
int g_exit_override = -1;
void OverrideExitStatus() {
  if (g_exit_override < 0) return;
  std::fflush(stdout);
  std::fflush(stderr);
  ::_exit(g_exit_override);
}

// Flagfiles nest; a file that names itself would loop.
constexpr int kMaxFlagfileDepth = 8;

// What is wrong with a flag as given ("--name" without a value when `value`
// is empty), or nothing: an unknown name, a missing value, a value its type
// does not parse (gflags' own checks, in the project's words).
std::optional<std::string> CheckFlag(const std::string& name,
                                     const std::optional<std::string>& value) {
  gflags::CommandLineFlagInfo info;
  if (!gflags::GetCommandLineFlagInfo(name.c_str(), &info)) {
    const bool negated_bool = !value && name.rfind("no", 0) == 0 &&
                              gflags::GetCommandLineFlagInfo(name.substr(2).c_str(), &info) &&
                              info.type == "bool";
    if (negated_bool) return std::nullopt;
    return "unknown flag --" + name;
  }
  if (!value) {
    if (info.type == "bool") return std::nullopt;
    return "--" + name + " needs a value (--" + name + "=...)";
  }
  const std::string& v = *value;
  const char* begin = v.c_str();
  char* end = nullptr;
  bool ok = true;
  errno = 0;
  if (info.type == "bool") {
    static const char* const kWords[] = {"true", "false", "t", "f", "yes", "no", "y", "n", "1", "0"};
    std::string lower = v;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    ok = std::find(std::begin(kWords), std::end(kWords), lower) != std::end(kWords);
  } else if (info.type == "int32" || info.type == "int64") {
    const long long n = std::strtoll(begin, &end, 10);
    ok = !v.empty() && end == begin + v.size() && errno != ERANGE &&
         (info.type == "int64" || (n >= INT32_MIN && n <= INT32_MAX));
  } else if (info.type == "uint32" || info.type == "uint64") {
    const unsigned long long n = std::strtoull(begin, &end, 10);
    const size_t sign = v.find_first_not_of(" \t");
    ok = sign != std::string::npos && v[sign] != '-' && end == begin + v.size() &&
         errno != ERANGE && (info.type == "uint64" || n <= UINT32_MAX);
  } else if (info.type == "double") {
    // gflags refuses what strtod flags as out of range (overflow, subnormal).
    std::strtod(begin, &end);
    ok = !v.empty() && end == begin + v.size() && errno == 0;
  }
  if (!ok) {
    const std::string what = info.type == "bool"     ? "true or false"
                             : info.type == "double" ? "a number"
                             : info.type[0] == 'u'   ? "a whole number >= 0 (" + info.type + ")"
                                                     : "a whole number (" + info.type + ")";
    return "--" + name + ": '" + v + "' is not " + what;
  }
  return std::nullopt;
}

// Checks the flagfile and the ones it names; exits with kExitUsage naming
// the file (and line) on the first problem.  `named_by`: the flagfile that
// names this one ("" for the command line).
void CheckFlagfile(const std::string& path, const std::string& named_by, int depth) {
  const std::string where = named_by.empty() ? "--flagfile: " : named_by + ": --flagfile: ";
  if (depth > kMaxFlagfileDepth) {
    InputError(where + "flagfiles nested more than " + std::to_string(kMaxFlagfileDepth) +
               " deep (does one name itself?)");
  }
  std::string text, error;
  if (!ReadRegularFile(path, kMaxFlagfileBytes, &text, &error)) InputError(where + error);
  std::vector<std::string> nested;
  if (const std::optional<std::string> problem = CheckFlagfileText(text, path, &nested)) {
    InputError(*problem);
  }
  for (const std::string& file : nested) CheckFlagfile(file, path, depth + 1);
}

// Checks every flag of the command line (--name=value, --name value, one or
// two dashes, as gflags reads them) and the flagfiles it names; exits with
// kExitUsage on the first problem.
void CheckCommandLine(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--") break;
    if (arg.size() < 2 || arg[0] != '-') continue;  // InitTool rejects it after parsing
    arg.erase(0, arg[1] == '-' ? 2 : 1);
    const size_t eq = arg.find('=');
    const std::string name = arg.substr(0, eq);
    std::optional<std::string> value;
    if (eq != std::string::npos) {
      value = arg.substr(eq + 1);
    } else if (gflags::CommandLineFlagInfo info;
               gflags::GetCommandLineFlagInfo(name.c_str(), &info) && info.type != "bool" &&
               i + 1 < argc) {
      value = argv[++i];  // gflags takes the next argument as the value
    }
    if (const std::optional<std::string> problem = CheckFlag(name, value)) InputError(*problem);
    if (name == "flagfile" && value) CheckFlagfile(*value, "", 1);
  }
}

}  // namespace

std::optional<std::string> CheckFlagfileText(const std::string& text, const std::string& name,
                                             std::vector<std::string>* nested) {
  std::stringstream stream(text);
  std::string line;
  int number = 0;
  auto at = [&](const std::string& what) {
    return name + ":" + std::to_string(number) + ": " + what;
  };
  for (size_t k = 0; k < text.size(); ++k) {
    const unsigned char c = static_cast<unsigned char>(text[k]);
    // A carriage return ends a line only before a newline (gflags would end
    // the line there too and read the rest as a line of its own).
    const bool line_end = c == '\n' || (c == '\r' && (k + 1 == text.size() || text[k + 1] == '\n'));
    if ((c < 0x20 && c != '\t' && !line_end) || c == 0x7f) {
      number = 1 + static_cast<int>(std::count(text.begin(), text.begin() + k, '\n'));
      return at("a control character (byte " + std::to_string(c) +
                "): not a text file of flags");
    }
  }
  while (std::getline(stream, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string entry = line.substr(first);
    if (entry[0] != '-' || entry.size() < 2 || (entry[1] == '-' && entry.size() < 3)) {
      return at("expected '--flag=value' (a line without dashes would make gflags skip "
                "every line after it), got '" + entry + "'");
    }
    const std::string flag = entry.substr(entry[1] == '-' ? 2 : 1);
    const size_t eq = flag.find('=');
    const std::string flag_name = flag.substr(0, eq);
    const std::optional<std::string> value =
        eq == std::string::npos ? std::nullopt : std::optional<std::string>(flag.substr(eq + 1));
    if (const std::optional<std::string> problem = CheckFlag(flag_name, value)) {
      return at(*problem);
    }
    if (flag_name == "flagfile") nested->push_back(*value);
  }
  return std::nullopt;
}

void CheckOutputs(const OutputFiles& outputs) {
  if (const std::optional<OptionError> error = outputs.Check()) {
    FlagError(error->field, error->message);
  }
}

const std::string& ToolName() { return MutableToolName(); }

void InitTool(const char* usage, int* argc, char*** argv) {
  const std::string argv0 = (*argv)[0];
  const size_t slash = argv0.find_last_of('/');
  MutableToolName() = slash == std::string::npos ? argv0 : argv0.substr(slash + 1);
  CheckCommandLine(*argc, *argv);
  gflags::SetUsageMessage(usage);
  FLAGS_logtostderr = true;
  std::atexit(OverrideExitStatus);
  g_exit_override = kExitUsage;
  gflags::ParseCommandLineNonHelpFlags(argc, argv, /*remove_flags=*/true);
  g_exit_override = kExitOk;
  gflags::HandleCommandLineHelpFlags();  // exits only if a help flag was given
  g_exit_override = -1;
  google::InitGoogleLogging((*argv)[0]);
  if (*argc > 1) {
    std::cerr << ToolName() << ": unexpected argument '" << (*argv)[1]
              << "' (flags are written --name=value)\n";
    std::exit(kExitUsage);
  }
}

void FlagError(const std::string& flag, const std::string& message) {
  std::cerr << ToolName() << ": --" << flag << ": " << message << "\n";
  std::exit(kExitUsage);
}

void InputError(const std::string& message) {
  std::cerr << ToolName() << ": " << message << "\n";
  std::exit(kExitUsage);
}

bool ParseFiniteList(const std::string& text, int count,
                     std::vector<double>* values, std::string* why) {
  values->clear();
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    // Blanks around an entry are allowed: "1, 2, 3".
    const size_t first = item.find_first_not_of(" \t");
    const size_t last = item.find_last_not_of(" \t");
    const std::string entry =
        first == std::string::npos ? "" : item.substr(first, last - first + 1);
    double v;
    if (!ParseFiniteNumber(entry, &v)) {
      char* end = nullptr;
      std::strtod(entry.c_str(), &end);
      const bool number = !entry.empty() && end == entry.c_str() + entry.size();
      *why = "'" + item + "' is not a " + (number ? "finite number" : "number");
      return false;
    }
    values->push_back(v);
  }
  if (!text.empty() && text.back() == ',') {
    *why = "trailing comma";
    return false;
  }
  if (static_cast<int>(values->size()) != count) {
    *why = "expected " + std::to_string(count) + " comma-separated numbers, got " +
           std::to_string(values->size());
    return false;
  }
  return true;
}

double Median(std::vector<double> v) {
  CHECK(!v.empty()) << "median of no samples";
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace tools
}  // namespace biped
