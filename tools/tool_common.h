// What every command-line tool of the project shares: flag parsing with the
// project's exit codes, parsers for list-valued flags, the benchmarks' median.
#ifndef BIPED_TOOLS_TOOL_COMMON_H_
#define BIPED_TOOLS_TOOL_COMMON_H_

#include <string>
#include <vector>

namespace biped {
namespace tools {

// Exit codes of every tool.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;  // ran, but the result is unusable
constexpr int kExitUsage = 2;    // bad flag or bad input file

// Parses the command line (gflags) and sets up logging to stderr.  A flag
// gflags itself rejects (unknown flag, "abc" for a double) exits with
// kExitUsage like every other usage error; --help exits with 0.
void InitTool(const char* usage, int* argc, char*** argv);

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
