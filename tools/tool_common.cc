#include "tool_common.h"

#include <algorithm>
#include <cerrno>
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

}  // namespace

const std::string& ToolName() { return MutableToolName(); }

void InitTool(const char* usage, int* argc, char*** argv) {
  const std::string argv0 = (*argv)[0];
  const size_t slash = argv0.find_last_of('/');
  MutableToolName() = slash == std::string::npos ? argv0 : argv0.substr(slash + 1);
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
    const char* begin = item.c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(begin, &end);
    while (end != nullptr && (*end == ' ' || *end == '\t')) ++end;
    if (item.empty() || end == begin || *end != '\0') {
      *why = "'" + item + "' is not a number";
      return false;
    }
    if (!std::isfinite(v) || errno == ERANGE) {
      *why = "'" + item + "' is not a finite number";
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
