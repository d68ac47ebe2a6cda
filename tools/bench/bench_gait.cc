// bench_gait: cold-start time of the paper's gait optimization (Table 2,
// N = 50), repeated, with Ceres' own breakdown of where the time goes.
//
//   build/tools/bench_gait --repetitions=7
//   build/tools/bench_gait --linear_solver=dense_schur
//
// Each repetition builds the problem from the plain interpolation and solves
// it to the tolerances; the table gives medians over the repetitions (the
// Ceres times summed over the continuation stages of one solve).
#include <algorithm>
#include <chrono>
#include <optional>
#include <cstdio>
#include <string>
#include <vector>

#include "biped/gait_problem.h"
#include "gflags/gflags.h"
#include "tool_common.h"

DEFINE_int32(repetitions, 7, "solves to time (>= 1)");
DEFINE_int32(N, 50, "number of intervals (even)");
DEFINE_string(linear_solver, "sparse_schur",
              "Ceres linear solver: sparse_schur, sparse_normal_cholesky, dense_schur, "
              "iterative_schur, dense_qr");
DEFINE_string(sparse_library, "suite_sparse",
              "sparse backend: suite_sparse, cx_sparse, eigen_sparse");

namespace biped {
namespace {

int Run() {
  if (FLAGS_repetitions < 1) tools::FlagError("repetitions", "must be >= 1");
  GaitProblemOptions options;
  options.num_intervals = FLAGS_N;
  if (!ceres::StringToLinearSolverType(FLAGS_linear_solver, &options.linear_solver)) {
    tools::FlagError("linear_solver", "unknown solver '" + FLAGS_linear_solver + "'");
  }
  if (!ceres::StringToSparseLinearAlgebraLibraryType(FLAGS_sparse_library,
                                                     &options.sparse_library)) {
    tools::FlagError("sparse_library", "unknown library '" + FLAGS_sparse_library + "'");
  }
  if (const std::optional<OptionError> error = options.Validate()) {
    tools::FlagError(error->field == "num_intervals" ? "N" : error->field, error->message);
  }

  const BipedModel model;
  std::vector<double> wall, preprocess, jacobian, residual, linear, iterations, stages, cost;
  bool all_converged = true;
  for (int r = 0; r < FLAGS_repetitions; ++r) {
    const auto start = std::chrono::steady_clock::now();
    GaitProblem problem(model, options);
    const GaitSolveResult result = problem.Solve();
    wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                       .count());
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
  std::printf("gait optimization, N = %d, %s/%s, %d repetitions, converged: %s\n", FLAGS_N,
              FLAGS_linear_solver.c_str(), FLAGS_sparse_library.c_str(), FLAGS_repetitions,
              all_converged ? "all" : "NOT ALL");
  std::printf("  median wall time        %8.4f s  (min %.4f, max %.4f)\n", total,
              *std::min_element(wall.begin(), wall.end()),
              *std::max_element(wall.begin(), wall.end()));
  std::printf("  stages, iterations      %4.0f, %4.0f\n", tools::Median(stages), tools::Median(iterations));
  std::printf("  J1                      %.10f\n", tools::Median(cost));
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
  biped::tools::InitTool("time the paper's gait optimization\n  bench_gait --repetitions=7",
                         &argc, &argv);
  return biped::Run();
}
