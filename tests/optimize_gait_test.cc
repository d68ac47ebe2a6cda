// optimize_gait's command-line contract.
#include <cctype>
#include <cstdio>
#include <ostream>
#include <string>

#include "biped/gait.h"
#include "gtest/gtest.h"
#include "tool_runner.h"

namespace biped {
namespace {

using testing::RunTool;

TEST(OptimizeGaitTest, WritesAGaitFileWithEveryRequiredHeader) {
  const std::string out = ::testing::TempDir() + "/optimize_gait_test.csv";
  std::remove(out.c_str());
  const auto r = RunTool("optimize_gait", "--N=10 --out=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  for (const char* printed : {"stage  0", "Ceres Solver Report", "constraint violations",
                              "T = ", "step length = ", "mean speed = ", "J1 = ", "wall time"}) {
    EXPECT_NE(r.out.find(printed), std::string::npos) << printed;
  }
  Gait gait;
  std::string error;
  ASSERT_TRUE(ReadGaitFile(out, &gait, &error)) << error;
  EXPECT_EQ(gait.N, 10);
  EXPECT_GT(gait.cost, 0.0);
  std::remove(out.c_str());
}

TEST(OptimizeGaitTest, UnmetTolerancesExitOneAndWriteNothing) {
  const std::string out = ::testing::TempDir() + "/optimize_gait_unmet.csv";
  std::remove(out.c_str());
  const auto r = RunTool("optimize_gait", "--N=10 --max_stages=1 --out=" + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("dynamics eq. 18"), std::string::npos);  // the violations
  EXPECT_NE(r.err.find("tolerances not met"), std::string::npos);
  EXPECT_FALSE(testing::FileExists(out));
}

struct BadFlag {
  const char* args;
  const char* names;
};
void PrintTo(const BadFlag& c, std::ostream* os) { *os << c.args; }


class OptimizeGaitBadFlagTest : public ::testing::TestWithParam<BadFlag> {};

TEST_P(OptimizeGaitBadFlagTest, ExitsTwoWithOneLine) {
  const std::string out = ::testing::TempDir() + "/optimize_gait_bad.csv";
  const auto r = RunTool("optimize_gait", std::string(GetParam().args) + " --out=" + out);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(GetParam().names), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_FALSE(testing::FileExists(out));
}

INSTANTIATE_TEST_SUITE_P(
    Flags, OptimizeGaitBadFlagTest,
    ::testing::Values(BadFlag{"--N=1", "--N"}, BadFlag{"--N=7", "even"},
                      BadFlag{"--vd=0", "--vd"}, BadFlag{"--vd=-1", "--vd"},
                      BadFlag{"--epsilon=1", "--epsilon"}, BadFlag{"--epsilon=0", "--epsilon"},
                      BadFlag{"--wu=-1", "--wu"},
                      BadFlag{"--x_min=0.9,-0.8,-0.8,-0.8,0,-5,-5,-5,-5,-5", "--x_min"},
                      BadFlag{"--u_min=0,600,-500,-500,-500", "--u_min"},
                      BadFlag{"--u_max=0,500,500", "--u_max"},
                      BadFlag{"--qf=0.32,0.25,0.09,-0.32,abc", "--qf"},
                      BadFlag{"--qf=1.5,0.25,0.09,-0.32,-0.25", "--qf"},
                      BadFlag{"--T_max_s=0.1", "--T_max_s"},
                      BadFlag{"--linear_solver=magic", "--linear_solver"},
                      BadFlag{"--N=abc", "N"}),
    [](const ::testing::TestParamInfo<BadFlag>& info) {
      return testing::FlagCaseName(info.param.args, info.index);
    });

}  // namespace
}  // namespace biped
