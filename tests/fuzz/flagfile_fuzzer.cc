// libFuzzer target: the flagfile check every tool runs before gflags reads a
// flagfile (tools/tool_common.cc CheckFlagfileText) and the list parser of
// the list-valued flags (ParseFiniteList), on arbitrary bytes.  A text the
// check accepts holds only blank lines, comments and known flags with
// well-typed values; gflags then reads it without complaint.  The seed
// corpus is tests/fuzz/corpus/flagfile.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "gflags/gflags.h"
#include "tool_common.h"

// Flags of every type gflags has, as a tool defines them.
DEFINE_bool(fuzz_bool, false, "a bool");
DEFINE_int32(fuzz_int32, 0, "an int32");
DEFINE_uint64(fuzz_uint64, 0, "a uint64");
DEFINE_double(fuzz_double, 0.0, "a double");
DEFINE_string(fuzz_string, "", "a string");

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> nested;
  const auto problem = biped::tools::CheckFlagfileText(text, "fuzz", &nested);
  if (problem && problem->rfind("fuzz:", 0) != 0) std::abort();  // names the file and line
  if (!problem) {
    // Accepted: gflags takes every line (nested flagfiles are not read here).
    std::string flags;
    for (size_t begin = 0; begin <= text.size();) {
      size_t end = text.find('\n', begin);
      if (end == std::string::npos) end = text.size();
      std::string line = text.substr(begin, end - begin);
      begin = end + 1;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const size_t first = line.find_first_not_of(" \t");
      if (first == std::string::npos || line[first] == '#') continue;
      // gflags' meta flags act rather than set a value (read a file or the
      // environment, print help and exit); the tools' own flags are what
      // the property is about.
      bool meta = false;
      for (const char* name : {"flagfile", "fromenv", "tryfromenv", "undefok", "help", "version"}) {
        meta |= line.find(name) != std::string::npos;
      }
      if (meta) continue;
      flags += line.substr(first) + "\n";
    }
    if (!gflags::ReadFlagsFromString(flags, "fuzz", /*errors_are_fatal=*/false)) std::abort();
  }
  std::vector<double> values;
  std::string why;
  for (const int count : {1, 5, 10}) biped::tools::ParseFiniteList(text, count, &values, &why);
  return 0;
}
