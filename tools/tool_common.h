// What every command-line tool of the project shares: flag parsing with the
// project's exit codes (flagfiles checked line by line), parsers for
// list-valued flags, output files checked before the run, the benchmarks'
// median.
#ifndef BIPED_TOOLS_TOOL_COMMON_H_
#define BIPED_TOOLS_TOOL_COMMON_H_

#include <optional>
#include <string>
#include <vector>

#include "biped/io.h"

namespace biped {
namespace tools {

// Exit codes of every tool.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;  // ran, but the result is unusable
constexpr int kExitUsage = 2;    // bad flag or bad input file

// Parses the command line (gflags) and sets up logging to stderr.  A flag
// gflags itself rejects (unknown flag, "abc" for a double) exits with
// kExitUsage like every other usage error; --help exits with 0.  Every
// --flagfile (and every flagfile it names) is checked first
// (CheckFlagfileText): gflags would skip an unknown flag there, and a line
// without dashes would make it ignore the rest of the file.
void InitTool(const char* usage, int* argc, char*** argv);

// The largest flagfile a tool reads (the project's are a few hundred bytes).
constexpr size_t kMaxFlagfileBytes = 1 << 20;

// The first problem of a flagfile's text, as "<name>:<line>: <what>": a line
// that is not blank, a '#' comment or '--flag[=value]' ('-flag' too), a flag
// this tool does not have, a NUL or other control character (a binary file).
// The flagfiles the text names go to *nested.
std::optional<std::string> CheckFlagfileText(const std::string& text, const std::string& name,
                                             std::vector<std::string>* nested);

// The outputs a tool will write, checked before any work: a bad one exits
// with kExitUsage naming its flag (OutputFiles::Check).
void CheckOutputs(const OutputFiles& outputs);

// Prints "<tool>: --<flag>: <message>" on one line to stderr and exits with
// kExitUsage.
[[noreturn]] void FlagError(const std::string& flag, const std::string& message);
// The same for an input file (message already names the file and line).
[[noreturn]] void InputError(const std::string& message);

// Parses "a,b,c" into exactly `count` finite numbers.
bool ParseFiniteList(const std::string& text, int count,
                     std::vector<double>* values, std::string* why);

// The median of the samples (the mean of the middle two for an even count);
// the benchmarks' statistic.  `v` must not be empty.
double Median(std::vector<double> v);

// The tool's name (argv[0] without its folder), for messages.
const std::string& ToolName();

}  // namespace tools
}  // namespace biped

#endif  // BIPED_TOOLS_TOOL_COMMON_H_
