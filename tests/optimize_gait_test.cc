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

}  // namespace
}  // namespace biped
