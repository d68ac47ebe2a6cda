// bench_ipopt: the paper's gait problem (§3.1, eq. 11-26, Table 2) solved by
// IPOPT as a constrained NLP (include/biped/ipopt_gait_nlp.h) and by Ceres'
// augmented-Lagrangian continuation (GaitProblem) with each linear solver,
// from the same initial guess, to the same tolerances, measured alike.
//
//   build/tools/bench_ipopt --repetitions=5
//   build/tools/bench_ipopt --ceres=sparse_schur/eigen_sparse --ipopt_hessians=lbfgs
//
// Every repetition is a cold start: a fresh GaitProblem (its plain
// interpolation is both solvers' guess), then the solve.  The table gives the
// median wall time over the repetitions, the iterations (Ceres: summed over
// the continuation stages), J1, the largest violation of each constraint
// family by GaitProblem::Violations() (IPOPT's solution is loaded into a
// GaitProblem to be measured by the same code), and |J1 - J1_ref| / J1_ref,
// the reference being the first IPOPT row.  Then, for every Ceres setting,
// IPOPT is started from Ceres' solution: if it stays at the same J1, Ceres'
// point is a local minimum to IPOPT's tolerance too.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "biped/gait_problem.h"
#include "biped/ipopt_gait_nlp.h"
#include "gflags/gflags.h"
#include "tool_common.h"

DEFINE_int32(repetitions, 5, "cold-start solves to time per solver (>= 1)");
DEFINE_int32(N, 50, "number of intervals (even, >= 4)");
DEFINE_string(ceres, "all",
              "Ceres settings to time, comma-separated linear_solver/sparse_library "
              "(sparse_schur/suite_sparse, sparse_schur/cx_sparse, sparse_schur/eigen_sparse, "
              "sparse_normal_cholesky/<library>, dense_schur, dense_qr, "
              "dense_normal_cholesky, iterative_schur/jacobi, iterative_schur/schur_jacobi), "
              "'all' for every one this Ceres has, or 'none'");
DEFINE_string(ipopt_hessians, "differenced_jets,lbfgs",
              "IPOPT rows, comma-separated: differenced_jets (the Lagrangian's Hessian by "
              "forward differences of the Jet gradients), lbfgs (limited-memory)");
DEFINE_int32(lbfgs_memory, 6, "IPOPT's limited_memory_max_history (>= 1)");
DEFINE_double(ipopt_tol, 1e-8, "IPOPT's tol, the overall scaled NLP error (> 0)");
DEFINE_int32(ipopt_max_iterations, 3000, "IPOPT's max_iter (>= 1)");
DEFINE_double(ipopt_bound_relax_factor, 0.0,
              "IPOPT's bound_relax_factor (>= 0; its own default 1e-8 breaks the dynamics "
              "tolerance, see ipopt_gait_nlp.h)");
DEFINE_int32(ipopt_print_level, 0, "IPOPT's print_level, 0..12");
DEFINE_string(ipopt_derivative_test, "none",
              "IPOPT's derivative checker on the first IPOPT solve: none, first-order, "
              "second-order");
DEFINE_bool(check_minima, true,
            "start IPOPT from every Ceres setting's solution and report where it ends");

namespace biped {
namespace {

using Clock = std::chrono::steady_clock;

// Two J1 agree ("the same local minimum") within this relative difference.
constexpr double kSameMinimumRelative = 1e-4;
// Highest print_level IPOPT has.
constexpr int kMaxIpoptPrintLevel = 12;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) items.push_back(item);
  return items;
}

std::string LoadAverage() {
  std::ifstream file("/proc/loadavg");
  std::string one, five, fifteen;
  file >> one >> five >> fifteen;
  return file ? one + " " + five + " " + fifteen : "unknown";
}

struct CeresSetting {
  std::string name;
  ceres::LinearSolverType linear_solver = ceres::SPARSE_SCHUR;
  ceres::SparseLinearAlgebraLibraryType sparse_library = ceres::SUITE_SPARSE;
  ceres::PreconditionerType preconditioner = ceres::JACOBI;
};

// "linear_solver[/library or preconditioner]"; false (and why) if unknown or
// not in this Ceres.
bool ParseCeresSetting(const std::string& text, CeresSetting* s, std::string* why) {
  const size_t slash = text.find('/');
  const std::string solver = text.substr(0, slash);
  const std::string rest = slash == std::string::npos ? "" : text.substr(slash + 1);
  s->name = text;
  if (!ceres::StringToLinearSolverType(solver, &s->linear_solver)) {
    *why = "unknown linear solver '" + solver + "' in '" + text + "'";
    return false;
  }
  const bool sparse = s->linear_solver == ceres::SPARSE_SCHUR ||
                      s->linear_solver == ceres::SPARSE_NORMAL_CHOLESKY;
  if (sparse) {
    if (!ceres::StringToSparseLinearAlgebraLibraryType(rest, &s->sparse_library)) {
      *why = "'" + text + "' needs a sparse library: " + solver + "/suite_sparse, /cx_sparse "
             "or /eigen_sparse";
      return false;
    }
    if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(s->sparse_library)) {
      *why = "this Ceres was built without " + rest;
      return false;
    }
  } else if (s->linear_solver == ceres::ITERATIVE_SCHUR) {
    if (!ceres::StringToPreconditionerType(rest, &s->preconditioner)) {
      *why = "'" + text + "' needs a preconditioner: iterative_schur/jacobi or /schur_jacobi";
      return false;
    }
  } else if (!rest.empty()) {
    *why = "'" + solver + "' takes no '/" + rest + "'";
    return false;
  }
  return true;
}

std::vector<CeresSetting> AllCeresSettings() {
  std::vector<std::string> names;
  for (const char* solver : {"sparse_schur", "sparse_normal_cholesky"}) {
    for (const char* library : {"suite_sparse", "cx_sparse", "eigen_sparse"}) {
      names.push_back(std::string(solver) + "/" + library);
    }
  }
  for (const char* name : {"dense_schur", "dense_normal_cholesky", "dense_qr",
                           "iterative_schur/jacobi", "iterative_schur/schur_jacobi"}) {
    names.push_back(name);
  }
  std::vector<CeresSetting> settings;
  for (const std::string& name : names) {
    CeresSetting s;
    std::string why;
    if (ParseCeresSetting(name, &s, &why)) {
      settings.push_back(s);
    } else {
      std::printf("skipped %s: %s\n", name.c_str(), why.c_str());
    }
  }
  return settings;
}

// One row of the table.
struct Row {
  std::string solver;
  std::vector<double> wall_s;
  std::string iterations;
  double j1 = 0.0;
  ConstraintViolations violations;
  bool ok = true;  // every repetition met every tolerance (and IPOPT succeeded)
  std::string status;
  std::string breakdown;  // where the time goes, one line
};

GaitProblemOptions ProblemOptions() {
  GaitProblemOptions o;
  o.num_intervals = FLAGS_N;
  return o;
}

IpoptGaitSettings IpoptSettings(IpoptHessian hessian) {
  IpoptGaitSettings s;
  s.hessian = hessian;
  s.lbfgs_memory = FLAGS_lbfgs_memory;
  s.tol = FLAGS_ipopt_tol;
  s.max_iterations = FLAGS_ipopt_max_iterations;
  s.print_level = FLAGS_ipopt_print_level;
  s.bound_relax_factor = FLAGS_ipopt_bound_relax_factor;
  return s;
}

Row TimeIpopt(const BipedModel& model, IpoptHessian hessian, const std::string& name,
              bool derivative_test) {
  Row row;
  row.solver = "IPOPT, " + name;
  std::vector<double> iterations, evaluation, hessian_s;
  for (int r = 0; r < FLAGS_repetitions; ++r) {
    IpoptGaitSettings settings = IpoptSettings(hessian);
    if (derivative_test && r == 0) settings.derivative_test = FLAGS_ipopt_derivative_test;
    const auto start = Clock::now();
    GaitProblem problem(model, ProblemOptions());
    const IpoptGaitResult result = SolveGaitWithIpopt(model, settings, &problem);
    row.wall_s.push_back(SecondsSince(start));
    iterations.push_back(result.iterations);
    evaluation.push_back(result.evaluation_time_s);
    hessian_s.push_back(result.hessian_time_s);
    row.j1 = problem.CostJ1();
    row.violations = problem.Violations();
    row.ok &= result.solved && problem.WithinTolerances(row.violations);
    row.status = result.status;
  }
  char text[64];
  std::snprintf(text, sizeof(text), "%.0f", Median(iterations));
  row.iterations = text;
  const double total = Median(row.wall_s);
  char line[256];
  std::snprintf(line, sizeof(line),
                "%s: %s; our callbacks %.3f s (%.0f %%), of which the Hessian %.3f s; "
                "IPOPT itself (MUMPS, line search) the rest",
                row.solver.c_str(), row.status.c_str(), Median(evaluation),
                100 * Median(evaluation) / total, Median(hessian_s));
  row.breakdown = line;
  return row;
}

// Also keeps the last repetition's solution, for the minimum check.
Row TimeCeres(const BipedModel& model, const CeresSetting& setting, GaitVariables* solution) {
  Row row;
  row.solver = "Ceres, " + setting.name;
  GaitProblemOptions options = ProblemOptions();
  options.linear_solver = setting.linear_solver;
  options.sparse_library = setting.sparse_library;
  options.preconditioner = setting.preconditioner;
  std::vector<double> iterations, stages, jacobian, linear;
  for (int r = 0; r < FLAGS_repetitions; ++r) {
    const auto start = Clock::now();
    GaitProblem problem(model, options);
    const GaitSolveResult result = problem.Solve();
    row.wall_s.push_back(SecondsSince(start));
    iterations.push_back(result.total_iterations);
    stages.push_back(result.stages.size());
    double jac = 0.0, lin = 0.0;
    for (const StageReport& s : result.stages) {
      jac += s.summary.jacobian_evaluation_time_in_seconds +
             s.summary.residual_evaluation_time_in_seconds;
      lin += s.summary.linear_solver_time_in_seconds;
    }
    jacobian.push_back(jac);
    linear.push_back(lin);
    row.j1 = problem.CostJ1();
    row.violations = problem.Violations();
    row.ok &= result.converged;
    *solution = problem.Variables();
  }
  char text[64];
  std::snprintf(text, sizeof(text), "%.0f (%.0f stages)", Median(iterations), Median(stages));
  row.iterations = text;
  row.status = row.ok ? "converged" : "NOT converged";
  const double total = Median(row.wall_s);
  char line[256];
  std::snprintf(line, sizeof(line),
                "%s: %s; residuals and Jacobians %.3f s (%.0f %%), linear solver %.3f s "
                "(%.0f %%)",
                row.solver.c_str(), row.status.c_str(), Median(jacobian),
                100 * Median(jacobian) / total, Median(linear), 100 * Median(linear) / total);
  row.breakdown = line;
  return row;
}

void PrintTable(const std::vector<Row>& rows) {
  const double reference = rows.front().j1;
  std::printf(
      "\n| solver | wall time [s], median (min-max) | iterations | J1 | dynamics [N*m] | "
      "periodicity | joint rates [rad/s] | foot height [m] | q box [rad] | "
      "\\|J1 - J1_ref\\| / J1_ref | tolerances met |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    const ConstraintViolations& v = r.violations;
    std::printf("| %s | %.3f (%.3f-%.3f) | %s | %.8f | %.1e | %.1e | %.1e | %.1e | %.1e | "
                "%.1e | %s |\n",
                r.solver.c_str(), Median(r.wall_s),
                *std::min_element(r.wall_s.begin(), r.wall_s.end()),
                *std::max_element(r.wall_s.begin(), r.wall_s.end()), r.iterations.c_str(),
                r.j1, v.dynamics_nm, std::max(v.periodicity, v.final_posture),
                v.joint_rate_radps, std::max(v.clearance_m, v.foot_below_ground_m),
                std::max(v.q_box, v.u_box), std::abs(r.j1 - reference) / reference,
                r.ok ? "yes" : "NO");
  }
  std::printf("\nJ1_ref: the first row's J1.  Violations by GaitProblem::Violations(); "
              "tolerances: dynamics 1e-6 N*m, periodicity 1e-8, inequalities 1e-8.\n");
  std::printf("\nwhere the time goes (medians):\n");
  for (const Row& r : rows) std::printf("  %s\n", r.breakdown.c_str());
}

void ValidateFlags() {
  if (FLAGS_repetitions < 1) tools::FlagError("repetitions", "must be >= 1");
  if (FLAGS_N < 4 || FLAGS_N % 2 != 0) {
    tools::FlagError("N", "must be even and >= 4, got " + std::to_string(FLAGS_N));
  }
  if (FLAGS_lbfgs_memory < 1) tools::FlagError("lbfgs_memory", "must be >= 1");
  if (!(FLAGS_ipopt_tol > 0)) tools::FlagError("ipopt_tol", "must be > 0");
  if (FLAGS_ipopt_max_iterations < 1) tools::FlagError("ipopt_max_iterations", "must be >= 1");
  if (!(FLAGS_ipopt_bound_relax_factor >= 0)) {
    tools::FlagError("ipopt_bound_relax_factor", "must be >= 0");
  }
  if (FLAGS_ipopt_print_level < 0 || FLAGS_ipopt_print_level > kMaxIpoptPrintLevel) {
    tools::FlagError("ipopt_print_level", "must be in 0..12");
  }
  const std::string& test = FLAGS_ipopt_derivative_test;
  if (test != "none" && test != "first-order" && test != "second-order") {
    tools::FlagError("ipopt_derivative_test", "must be none, first-order or second-order");
  }
  const std::string invalid = ProblemOptions().Validate();
  if (!invalid.empty()) tools::InputError(invalid);
}

std::vector<std::pair<IpoptHessian, std::string>> IpoptRowsFromFlag() {
  std::vector<std::pair<IpoptHessian, std::string>> rows;
  for (const std::string& name : SplitList(FLAGS_ipopt_hessians)) {
    if (name == "differenced_jets") {
      rows.emplace_back(IpoptHessian::kDifferencedJets, "Hessian by differenced Jets");
    } else if (name == "lbfgs") {
      rows.emplace_back(IpoptHessian::kLimitedMemory,
                        "L-BFGS (memory " + std::to_string(FLAGS_lbfgs_memory) + ")");
    } else {
      tools::FlagError("ipopt_hessians", "unknown '" + name + "' (differenced_jets, lbfgs)");
    }
  }
  return rows;
}

std::vector<CeresSetting> CeresSettingsFromFlag() {
  if (FLAGS_ceres == "all") return AllCeresSettings();
  std::vector<CeresSetting> settings;
  if (FLAGS_ceres == "none") return settings;
  for (const std::string& name : SplitList(FLAGS_ceres)) {
    CeresSetting s;
    std::string why;
    if (!ParseCeresSetting(name, &s, &why)) tools::FlagError("ceres", why);
    settings.push_back(s);
  }
  return settings;
}

int Run() {
  ValidateFlags();
  const auto ipopt_rows = IpoptRowsFromFlag();
  const std::vector<CeresSetting> ceres_settings = CeresSettingsFromFlag();
  if (ipopt_rows.empty() && ceres_settings.empty()) {
    tools::FlagError("ipopt_hessians", "and --ceres leave nothing to run");
  }
  std::printf("gait problem of Table 2, N = %d, %d cold starts per solver; %u hardware "
              "threads, load average at start %s\n",
              FLAGS_N, FLAGS_repetitions, std::thread::hardware_concurrency(),
              LoadAverage().c_str());
  std::fflush(stdout);

  const BipedModel model;
  std::vector<Row> rows;
  for (size_t k = 0; k < ipopt_rows.size(); ++k) {
    rows.push_back(TimeIpopt(model, ipopt_rows[k].first, ipopt_rows[k].second, k == 0));
  }
  std::vector<GaitVariables> ceres_solutions;
  for (const CeresSetting& s : ceres_settings) {
    ceres_solutions.emplace_back();
    rows.push_back(TimeCeres(model, s, &ceres_solutions.back()));
  }
  PrintTable(rows);

  if (FLAGS_check_minima && !ceres_settings.empty()) {
    std::printf("\nIPOPT (%s) started from each Ceres solution:\n",
                ipopt_rows.empty() ? "Hessian by differenced Jets" : ipopt_rows[0].second.c_str());
    const IpoptHessian hessian =
        ipopt_rows.empty() ? IpoptHessian::kDifferencedJets : ipopt_rows[0].first;
    for (size_t k = 0; k < ceres_settings.size(); ++k) {
      GaitProblem problem(model, ProblemOptions());
      problem.SetVariables(ceres_solutions[k]);
      const double j1_ceres = problem.CostJ1();
      const IpoptGaitResult result = SolveGaitWithIpopt(model, IpoptSettings(hessian), &problem);
      const double j1 = problem.CostJ1();
      const bool same = std::abs(j1 - j1_ceres) <= kSameMinimumRelative * j1_ceres;
      std::printf("  %-36s J1 %.8f -> %.8f in %3d iterations (%s, tolerances %s): %s\n",
                  ceres_settings[k].name.c_str(), j1_ceres, j1, result.iterations,
                  result.status.c_str(),
                  problem.WithinTolerances(problem.Violations()) ? "met" : "NOT met",
                  same ? "a local minimum" : "NOT a local minimum (IPOPT moved on)");
    }
  }
  std::printf("\nload average at end %s\n", LoadAverage().c_str());
  bool all_ok = true;
  for (const Row& r : rows) all_ok &= r.ok;
  return all_ok ? tools::kExitOk : tools::kExitFailure;
}

}  // namespace
}  // namespace biped

int main(int argc, char** argv) {
  biped::tools::InitTool(
      "compare IPOPT and Ceres on the paper's gait problem\n  bench_ipopt --repetitions=5",
      &argc, &argv);
  return biped::Run();
}
