// Runs one of the project's tools as a child process and captures its exit
// status, stdout and stderr (the tests of the command-line contracts).
#ifndef BIPED_TESTS_TOOL_RUNNER_H_
#define BIPED_TESTS_TOOL_RUNNER_H_

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "gtest/gtest.h"

namespace biped {
namespace testing {

struct ToolResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

// `args` is appended to the tool's path as it is (quote it yourself).
inline ToolResult RunTool(const std::string& tool, const std::string& args) {
  // ctest runs tests in parallel: the capture files are named by process.
  static int call = 0;
  const std::string stem = ::testing::TempDir() + "/" + tool + "_" +
                           std::to_string(::getpid()) + "_" + std::to_string(call++);
  const std::string out = stem + "_stdout.txt";
  const std::string err = stem + "_stderr.txt";
  const std::string cmd = std::string(BIPED_TOOLS_DIR) + "/" + tool + " " + args + " >" + out +
                          " 2>" + err;
  const int status = std::system(cmd.c_str());
  ToolResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  std::remove(out.c_str());
  std::remove(err.c_str());
  return r;
}

// A gtest parameter name from a flag string: its letters and digits up to
// the first '=', then the case's index ("--q=1,2" -> "q_3").
inline std::string FlagCaseName(const char* text, size_t index) {
  std::string name;
  for (const char* c = text; *c && *c != '='; ++c) {
    if (std::isalnum(static_cast<unsigned char>(*c))) name += *c;
  }
  return name + "_" + std::to_string(index);
}

inline int CountLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace testing
}  // namespace biped

#endif  // BIPED_TESTS_TOOL_RUNNER_H_
