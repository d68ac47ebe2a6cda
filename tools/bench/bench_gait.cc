// bench_gait: time of the gait optimization, repeated, with Ceres' own
// breakdown of where the time goes.  The problem is the one optimize_gait's
// flags state (Table 2 by default, N = 50):
//
//   build/tools/bench/bench_gait --repetitions=7
//   build/tools/bench/bench_gait --flagfile=data/experiment_gait.flags --repetitions=7
//   build/tools/bench/bench_gait --flagfile=data/experiment_gait.flags --vd=0.6 --warm_start_from_vd=0.5
//   build/tools/bench/bench_gait --flagfile=data/experiment_gait.flags --warm_chain=0.55,0.6,0.65
//
// A cold start builds the problem from the plain interpolation and solves it
// to the tolerances.  --warm_start_from_vd solves the problem at that speed
// once (untimed), then times solves at --vd started from its gait (at equal
// phase, T scaled by the ratio of the speeds, as optimize_gait --init_gait)
// and, by --warm_penalties, from its multipliers (and weights); it
// prints the cold start's J1 at --vd beside the warm one.  --warm_chain is a
// continuation in vd as the gait library's chains: --vd cold, then every
// speed of the list from the solution before it (its gait, and by
// --warm_penalties its multipliers and weights), once each, timed one by one
// and in all.  The table gives
// medians over the repetitions (the Ceres times summed over the continuation
// stages of one solve).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "biped/gait_problem.h"
#include "gait_flags.h"
#include "gflags/gflags.h"
#include "tool_common.h"

DEFINE_int32(repetitions, 7, "solves to time (>= 1)");
DEFINE_double(warm_start_from_vd, 0.0,
              "if > 0, time warm starts at --vd from the solution at this speed (m/s, in "
              "(0, 5], not --vd); 0: cold starts");
DEFINE_string(warm_penalties, "none",
              "with --warm_start_from_vd, what else the warm start takes from that solution: "
              "'none' (its gait alone: soft weights, zero multipliers), 'multipliers' (its "
              "multipliers, the initial weights), 'all' (its multipliers and its final "
              "weights)");

DEFINE_string(warm_chain, "",
              "if set, speeds a,b,c (m/s): --vd is solved cold, then each speed from the "
              "solution before it, carrying what --warm_penalties says; one pass, each solve "
              "and the whole chain timed (not with --warm_start_from_vd)");

namespace biped {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The neighbour's solution a warm start begins from.
struct WarmStart {
  Gait gait;
  GaitPenaltyState state;
  double vd_mps = 0.0;
};

// Starts problem (at options' speed) from warm: its gait at equal phase, T
// scaled by the ratio of the speeds, and what --warm_penalties carries.
void StartFrom(const WarmStart& warm, const GaitProblemOptions& options, GaitProblem* problem) {
  problem->InitializeFromGait(warm.gait, warm.gait.T * warm.vd_mps / options.vd_mps);
  if (FLAGS_warm_penalties == "none") return;
  GaitPenaltyState state = warm.state;
  if (FLAGS_warm_penalties == "multipliers") state.rho = options.initial_rho;
  problem->SetPenaltyState(state);
}

// The speeds of --warm_chain, each a valid --vd.
std::vector<double> ChainSpeeds(const GaitProblemOptions& options) {
  std::vector<double> speeds;
  size_t begin = 0;
  while (begin <= FLAGS_warm_chain.size()) {
    const size_t end = std::min(FLAGS_warm_chain.find(',', begin), FLAGS_warm_chain.size());
    const std::string item = FLAGS_warm_chain.substr(begin, end - begin);
    char* rest = nullptr;
    const double vd = std::strtod(item.c_str(), &rest);
    GaitProblemOptions o = options;
    o.vd_mps = vd;
    if (item.empty() || *rest != '\0' || o.Validate()) {
      tools::FlagError("warm_chain", "'" + item + "' is not a speed in (0, 5] m/s");
    }
    speeds.push_back(vd);
    begin = end + 1;
  }
  return speeds;
}

int RunChain(const BipedModel& model, const GaitProblemOptions& options) {
  const std::vector<double> speeds = ChainSpeeds(options);
  const auto start = std::chrono::steady_clock::now();
  GaitProblem first(model, options);
  GaitSolveResult result = first.Solve();
  std::printf("warm chain, N = %d, carrying %s\n", options.num_intervals,
              FLAGS_warm_penalties == "all"           ? "the gait, multipliers and weights"
              : FLAGS_warm_penalties == "multipliers" ? "the gait and multipliers"
                                                      : "the gait alone");
  std::printf("  vd = %.2f cold:       %s, %2zu stages, %4d iterations, %.3f s, J1 %.8f\n",
              options.vd_mps, result.converged ? "converged" : "NOT converged",
              result.stages.size(), result.total_iterations, result.wall_time_s, first.CostJ1());
  if (!result.converged) return tools::kExitFailure;
  WarmStart warm{first.ToGait(), first.PenaltyState(), options.vd_mps};
  for (const double vd : speeds) {
    GaitProblemOptions o = options;
    o.vd_mps = vd;
    GaitProblem problem(model, o);
    StartFrom(warm, o, &problem);
    result = problem.Solve();
    std::printf("  vd = %.2f from %.2f:  %s, %2zu stages, %4d iterations, %.3f s, J1 %.8f\n", vd,
                warm.vd_mps, result.converged ? "converged" : "NOT converged",
                result.stages.size(), result.total_iterations, result.wall_time_s,
                problem.CostJ1());
    if (!result.converged) return tools::kExitFailure;
    warm = WarmStart{problem.ToGait(), problem.PenaltyState(), vd};
  }
  std::printf("  the chain: %.3f s\n", SecondsSince(start));
  return tools::kExitOk;
}

int Run() {
  if (FLAGS_repetitions < 1) tools::FlagError("repetitions", "must be >= 1");
  const BipedModel model;
  const GaitProblemOptions options = tools::GaitOptionsFromFlags(model);
  std::optional<WarmStart> warm;
  double cold_j1 = 0.0;
  if (FLAGS_warm_penalties != "none" && FLAGS_warm_penalties != "multipliers" &&
      FLAGS_warm_penalties != "all") {
    tools::FlagError("warm_penalties", "must be none, multipliers or all, got '" +
                                           FLAGS_warm_penalties + "'");
  }
  if (!FLAGS_warm_chain.empty()) {
    if (FLAGS_warm_start_from_vd != 0.0) {
      tools::FlagError("warm_chain", "cannot be used with --warm_start_from_vd");
    }
    return RunChain(model, options);
  }
  if (FLAGS_warm_start_from_vd != 0.0) {
    GaitProblemOptions neighbour = options;
    neighbour.vd_mps = FLAGS_warm_start_from_vd;
    if (neighbour.Validate() || FLAGS_warm_start_from_vd == options.vd_mps) {
      tools::FlagError("warm_start_from_vd", "must be 0 or a speed in (0, 5] m/s other than "
                                             "--vd, got " + FormatShort(FLAGS_warm_start_from_vd));
    }
    GaitProblem from(model, neighbour);
    const GaitSolveResult solved = from.Solve();
    GaitProblem cold(model, options);
    const GaitSolveResult cold_result = cold.Solve();
    cold_j1 = cold.CostJ1();
    std::printf("warm start from vd = %g m/s: its cold solve %s, %d iterations, J1 %.10f; "
                "cold start at vd = %g m/s: %s, %d iterations, %.4f s, J1 %.10f\n",
                neighbour.vd_mps, solved.converged ? "converged" : "NOT converged",
                solved.total_iterations, from.CostJ1(), options.vd_mps,
                cold_result.converged ? "converged" : "NOT converged",
                cold_result.total_iterations, cold_result.wall_time_s, cold_j1);
    if (!solved.converged) return tools::kExitFailure;
    warm = WarmStart{from.ToGait(), from.PenaltyState(), neighbour.vd_mps};
  }

  std::vector<double> wall, preprocess, jacobian, residual, linear, iterations, stages, cost;
  bool all_converged = true;
  for (int r = 0; r < FLAGS_repetitions; ++r) {
    const auto start = std::chrono::steady_clock::now();
    GaitProblem problem(model, options);
    if (warm) StartFrom(*warm, options, &problem);
    const GaitSolveResult result = problem.Solve();
    wall.push_back(SecondsSince(start));
    all_converged &= result.converged;
    double pre = 0, jac = 0, res = 0, lin = 0;
    for (const StageReport& s : result.stages) {
      pre += s.summary.preprocessor_time_in_seconds;
      jac += s.summary.jacobian_evaluation_time_in_seconds;
      res += s.summary.residual_evaluation_time_in_seconds;
      lin += s.summary.linear_solver_time_in_seconds;
    }
    preprocess.push_back(pre);
    jacobian.push_back(jac);
    residual.push_back(res);
    linear.push_back(lin);
    iterations.push_back(result.total_iterations);
    stages.push_back(result.stages.size());
    cost.push_back(problem.CostJ1());
  }
  const double total = tools::Median(wall);
  std::printf("gait optimization, N = %d, vd = %g m/s, %s start, %s/%s, %d repetitions, "
              "converged: %s\n",
              options.num_intervals, options.vd_mps,
              !warm                                  ? "cold"
              : FLAGS_warm_penalties == "all"        ? "warm (gait, multipliers, weights)"
              : FLAGS_warm_penalties == "multipliers" ? "warm (gait, multipliers)"
                                                     : "warm (gait alone)",
              ceres::LinearSolverTypeToString(options.linear_solver),
              ceres::SparseLinearAlgebraLibraryTypeToString(options.sparse_library),
              FLAGS_repetitions, all_converged ? "all" : "NOT ALL");
  std::printf("  median wall time        %8.4f s  (min %.4f, max %.4f)\n", total,
              *std::min_element(wall.begin(), wall.end()),
              *std::max_element(wall.begin(), wall.end()));
  std::printf("  stages, iterations      %4.0f, %4.0f\n", tools::Median(stages),
              tools::Median(iterations));
  std::printf("  J1                      %.10f\n", tools::Median(cost));
  if (warm) {
    std::printf("  |J1 - J1_cold| / J1_cold %.1e\n",
                std::abs(tools::Median(cost) - cold_j1) / cold_j1);
  }
  std::printf("  where the time goes (medians, summed over stages):\n");
  std::printf("    Jacobian evaluation   %8.4f s  (%4.1f %%)\n", tools::Median(jacobian),
              100 * tools::Median(jacobian) / total);
  std::printf("    residual evaluation   %8.4f s  (%4.1f %%)\n", tools::Median(residual),
              100 * tools::Median(residual) / total);
  std::printf("    linear solver         %8.4f s  (%4.1f %%)\n", tools::Median(linear),
              100 * tools::Median(linear) / total);
  std::printf("    preprocessor          %8.4f s  (%4.1f %%)\n", tools::Median(preprocess),
              100 * tools::Median(preprocess) / total);
  std::printf("    per iteration         %8.3f ms\n", 1e3 * total / tools::Median(iterations));
  return all_converged ? tools::kExitOk : tools::kExitFailure;
}

}  // namespace
}  // namespace biped

int main(int argc, char** argv) {
  biped::tools::InitTool(
      "time the gait optimization (optimize_gait's problem flags)\n"
      "  bench_gait --flagfile=data/paper_gait.flags --repetitions=7",
      &argc, &argv);
  return biped::Run();
}
