// optimize_gait's command-line contract.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "biped/gait.h"
#include "biped/model.h"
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

// The experiments' problem (data/experiment_gait.flags) means the same at
// every N: its landing is stated in continuous time (README, "The
// experiments' gait").  At N = 50 and 100: J1 within 1 % of each other, the
// swing foot never below the ground on the interpolant at 1 ms resolution,
// and a transversal touchdown at the flagfile's speed.  (N = 200 takes
// longer: tools/experiments/gait_sweep.py.)
TEST(OptimizeGaitTest, ExperimentsLandingIsTheSameAtEveryN) {
  const std::string flags =
      "--flagfile=" + std::string(BIPED_SOURCE_DIR) + "/data/experiment_gait.flags";
  const BipedModel model;
  double cost[2];
  const int grids[2] = {50, 100};
  for (int k = 0; k < 2; ++k) {
    const std::string out =
        ::testing::TempDir() + "/optimize_gait_n" + std::to_string(grids[k]) + ".csv";
    std::remove(out.c_str());
    const auto r = RunTool("optimize_gait",
                           flags + " --N=" + std::to_string(grids[k]) + " --out=" + out);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    Gait gait;
    std::string error;
    ASSERT_TRUE(ReadGaitFile(out, &gait, &error)) << error;
    cost[k] = gait.cost;
    const LowestSwingFootBetweenNodes lowest =
        FindLowestSwingFootOnInterpolant(model, gait, 1e-3);
    EXPECT_GT(lowest.height_m, -1e-6) << "N = " << grids[k] << ", t = " << lowest.t_s;
    // The landing profile min(5 mm, 0.2 m/s (T - t)) holds between the nodes
    // too, up to the samples' spacing (dt / 4 at most 4.3 ms here).
    for (double t = 0.5 * gait.T; t < gait.T; t += 1e-3) {
      const double height = model.Position(Point::kSwingFoot, InterpolateGait(gait, t).q)(1);
      EXPECT_GT(height, std::min(0.005, 0.2 * (gait.T - t)) - 1e-4)
          << "N = " << grids[k] << ", t = " << t;
    }
    EXPECT_LE(TouchdownVerticalVelocity(model, gait), -0.2 + 1e-8) << "N = " << grids[k];
    std::remove(out.c_str());
  }
  EXPECT_LT(std::abs(cost[1] - cost[0]), 0.01 * cost[0]) << cost[0] << " " << cost[1];
}

// The committed gaits are what their flagfiles make (the header's keys, J1
// and the columns), so that data/ and the report's gaits agree.
// Continuation in vd (tools/experiments/gait_library.py): started from the
// committed library's vd = 0.5 gait with T scaled by the speeds' ratio, the
// vd = 0.55 solve reaches the cold start's J1 (measured: 6e-9 relative).  A
// feasible start is not an optimum: the neighbour's gait meets every
// constraint at any vd (vd enters only the cost), so a solve that stopped at
// the first feasible iterate would keep its J1 (0.1806, 15 % below the
// optimum's 0.2130).
TEST(OptimizeGaitTest, WarmStartFromANeighbourReachesTheColdStartsJ1) {
  const std::string flags = "--flagfile=" + std::string(BIPED_SOURCE_DIR) +
                            "/data/experiment_gait.flags --vd=0.55";
  const std::string init =
      std::string(BIPED_SOURCE_DIR) + "/data/gait_library/gait_vd0.50.csv";
  double cost[2];
  for (int k = 0; k < 2; ++k) {
    const std::string out = ::testing::TempDir() + "/optimize_gait_warm" + std::to_string(k) +
                            ".csv";
    std::remove(out.c_str());
    const auto r = RunTool("optimize_gait",
                           flags + (k == 1 ? " --init_gait=" + init +
                                                 " --init_gait_duration=scaled"
                                           : std::string()) +
                               " --out=" + out);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    if (k == 1) {
      EXPECT_NE(r.out.find("start from " + init), std::string::npos) << r.out;
    }
    Gait gait;
    std::string error;
    ASSERT_TRUE(ReadGaitFile(out, &gait, &error)) << error;
    cost[k] = gait.cost;
    std::remove(out.c_str());
  }
  EXPECT_NEAR(cost[1], cost[0], 1e-6 * cost[0]);
  Gait start;
  std::string error;
  ASSERT_TRUE(ReadGaitFile(init, &start, &error)) << error;
  EXPECT_GT(cost[1], 1.1 * start.cost);  // it moved off the feasible start
}

// The number after `key` in a tool's output.
double NumberAfter(const std::string& text, const std::string& key) {
  const size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos) << key << " in " << text;
  return at == std::string::npos ? std::nan("") : std::stod(text.substr(at + key.size()));
}

// bench_gait lives in tools/bench/: RunTool names its capture files after
// the tool's path, so that folder must exist under the temporary one too.
testing::ToolResult RunBenchGait(const std::string& args) {
  std::filesystem::create_directories(::testing::TempDir() + "/bench");
  return RunTool("bench/bench_gait", args);
}

// bench_gait states its problem by optimize_gait's flags: from the same
// flagfile both solve the same problem to the same J1.
TEST(OptimizeGaitTest, BenchGaitSolvesTheFlagfilesProblem) {
  const std::string flags = "--flagfile=" + std::string(BIPED_SOURCE_DIR) +
                            "/data/experiment_gait.flags --N=10";
  const auto optimized = RunTool("optimize_gait", flags);
  ASSERT_EQ(optimized.exit_code, 0) << optimized.out << optimized.err;
  const auto bench = RunBenchGait(flags + " --repetitions=1");
  ASSERT_EQ(bench.exit_code, 0) << bench.out << bench.err;
  EXPECT_NE(bench.out.find("N = 10,"), std::string::npos) << bench.out;
  const double j1 = NumberAfter(optimized.out, "\nJ1 = ");
  EXPECT_NEAR(NumberAfter(bench.out, "  J1 "), j1, 1e-9 * j1);
  // A warm start from a neighbouring speed reports its J1 against the cold
  // start's.
  const auto warm = RunBenchGait(
                            flags + " --vd=0.55 --warm_start_from_vd=0.5 --repetitions=1");
  ASSERT_EQ(warm.exit_code, 0) << warm.out << warm.err;
  EXPECT_NE(warm.out.find("warm (gait alone) start"), std::string::npos)
      << warm.out;
  EXPECT_NE(warm.out.find("|J1 - J1_cold| / J1_cold"), std::string::npos) << warm.out;
  // A chain solves each speed from the one before.
  const auto chain = RunBenchGait(flags + " --warm_chain=0.55,0.6 --warm_penalties=multipliers");
  ASSERT_EQ(chain.exit_code, 0) << chain.out << chain.err;
  EXPECT_NE(chain.out.find("vd = 0.60 from 0.55:  converged"), std::string::npos) << chain.out;
  EXPECT_NE(chain.out.find("the chain: "), std::string::npos) << chain.out;
}

TEST(OptimizeGaitTest, BenchGaitRejectsABadFlagInOneLine) {
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"--warm_start_from_vd=-1", "bench_gait: --warm_start_from_vd: must be 0 or"},
           {"--warm_start_from_vd=0.5", "bench_gait: --warm_start_from_vd: must be 0 or"},
           {"--warm_start_from_vd=nan", "bench_gait: --warm_start_from_vd: must be 0 or"},
           {"--N=7", "bench_gait: --N: must be even"},
           {"--repetitions=0", "bench_gait: --repetitions: must be >= 1"},
           {"--warm_penalties=some", "bench_gait: --warm_penalties: must be none, multipliers"},
           {"--warm_chain=0.6,,0.7", "bench_gait: --warm_chain: '' is not a speed"},
           {"--warm_chain=0.6,fast", "bench_gait: --warm_chain: 'fast' is not a speed"},
           {"--warm_chain=9", "bench_gait: --warm_chain: '9' is not a speed"},
           {"--warm_chain=0.6 --warm_start_from_vd=0.6",
            "bench_gait: --warm_chain: cannot be used with --warm_start_from_vd"}}) {
    const auto r = RunBenchGait(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(r.err.rfind(message, 0), 0u) << args << ": " << r.err;
    EXPECT_EQ(testing::CountLines(r.err), 1) << args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << args << ": " << r.out;
  }
}

TEST(OptimizeGaitTest, CommittedGaitsReproduceFromTheirFlagfiles) {
  const std::string data = std::string(BIPED_SOURCE_DIR) + "/data/";
  for (const auto& [flagfile, committed] :
       {std::pair<std::string, std::string>{"paper_gait.flags", "gait_vd0.5.csv"},
        {"experiment_gait.flags", "gait_vd0.5_experiment.csv"}}) {
    const std::string out = ::testing::TempDir() + "/optimize_gait_" + committed;
    std::remove(out.c_str());
    const auto r = RunTool("optimize_gait", "--flagfile=" + data + flagfile + " --out=" + out);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    Gait made, kept;
    std::string error;
    ASSERT_TRUE(ReadGaitFile(out, &made, &error)) << error;
    ASSERT_TRUE(ReadGaitFile(data + committed, &kept, &error)) << error;
    ASSERT_EQ(made.header.size(), kept.header.size()) << flagfile;
    for (size_t k = 0; k < made.header.size(); ++k) {
      EXPECT_EQ(made.header[k].first, kept.header[k].first) << flagfile;
    }
    EXPECT_NEAR(made.cost, kept.cost, 1e-9 * kept.cost) << flagfile;
    ASSERT_EQ(made.nodes.size(), kept.nodes.size());
    double largest = 0.0;
    for (size_t j = 0; j < made.nodes.size(); ++j) {
      const GaitNode &a = made.nodes[j], &b = kept.nodes[j];
      largest = std::max({largest, std::abs(a.t - b.t), (a.q - b.q).cwiseAbs().maxCoeff(),
                          (a.qd - b.qd).cwiseAbs().maxCoeff(),
                          (a.qdd - b.qdd).cwiseAbs().maxCoeff(),
                          (a.u - b.u).cwiseAbs().maxCoeff()});
    }
    // The same build reproduces them exactly; another compiler's round-off
    // moves the solution by far less than the tolerances.
    EXPECT_LT(largest, 1e-6) << flagfile;
    std::remove(out.c_str());
  }
}

}  // namespace
}  // namespace biped
