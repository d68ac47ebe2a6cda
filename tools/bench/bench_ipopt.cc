// bench_ipopt: the paper's gait problem (§3.1, eq. 11-26, Table 2) solved by
// IPOPT as a constrained NLP (include/biped/ipopt_gait_nlp.h) and by Ceres'
// augmented-Lagrangian continuation (GaitProblem) with each linear solver,
// from the same initial guess, to the same tolerances, measured alike.
//
//   build/tools/bench_ipopt --repetitions=5
//   build/tools/bench_ipopt --ceres=sparse_schur/eigen_sparse --ipopt_hessians=lbfgs
//   build/tools/bench_ipopt --quick     # GaitProblem's default Ceres path and
//                                       # IPOPT with exact Hessians only
//   build/tools/bench_ipopt --quick --ceres_speed_options   # Ceres at its best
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
#include <cctype>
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
DEFINE_int32(N, 50, "number of intervals (even, >= 4; the clearance node is N/2)");
DEFINE_string(ceres, "all",
              "Ceres settings to time, comma-separated linear_solver/sparse_library "
              "(sparse_schur/suite_sparse, sparse_schur/cx_sparse, sparse_schur/eigen_sparse, "
              "sparse_normal_cholesky/<library>, dense_schur, dense_qr, "
              "dense_normal_cholesky, iterative_schur/jacobi, iterative_schur/schur_jacobi), "
              "'all' for every one this Ceres has, or 'none'");
DEFINE_string(ipopt_hessians, "exact,differenced_jets,lbfgs",
              "IPOPT rows, comma-separated: exact (the Lagrangian's exact Hessian by "
              "second-order autodiff), differenced_jets (by forward differences of the Jet "
              "gradients), lbfgs (limited-memory)");
DEFINE_bool(quick, false,
            "only GaitProblem's default Ceres path and IPOPT with exact Hessians (not with "
            "--ceres, --ipopt_hessians or --check_minima), then their medians, iterations, J1 "
            "and the time ratio on one line each; exit 1 unless both J1 agree to 1e-6");
DEFINE_bool(ceres_speed_options, false,
            "every Ceres row with the opt-in speed options of the README's \"Speed\" "
            "(GaitProblemOptions: hold_crossed_rows, dynamics_by_chain_rule, loose_stages = 4; "
            "the default row also SPARSE_NORMAL_CHOLESKY): Ceres at its best beside IPOPT's");
DEFINE_bool(ipopt_timing_statistics, false,
            "IPOPT's own print_timing_statistics on the first cold start of each IPOPT row");
DEFINE_int32(lbfgs_memory, 6, "IPOPT's limited_memory_max_history (>= 1)");
DEFINE_string(ipopt_mu_strategy, "adaptive", "IPOPT's mu_strategy: adaptive, monotone");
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
// --quick's J1 agreement of the two solvers (their tolerances allow ~1e-8).
constexpr double kQuickSameJ1Relative = 1e-6;
// Highest print_level IPOPT has.
constexpr int kMaxIpoptPrintLevel = 12;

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

// One row of the table: a solver setting and its samples, one per cold start.
struct Row {
  std::string solver;
  bool is_ipopt = false;
  IpoptHessian hessian = IpoptHessian::kExact;  // IPOPT rows
  CeresSetting ceres;                                      // Ceres rows
  std::vector<double> wall_s, iterations, stages;
  // Where the time goes: IPOPT: our callbacks, of which the Hessian;
  // Ceres: residual and Jacobian evaluation, the linear solver.
  std::vector<double> part_a_s, part_b_s;
  double j1 = 0.0;
  ConstraintViolations violations;
  bool ok = true;  // every cold start met every tolerance (and IPOPT succeeded)
  std::string status;
  GaitVariables solution;  // the last cold start's, for the minimum check
};

// --ceres_speed_options on the options of a Ceres row.
void ApplySpeedOptions(GaitProblemOptions* o) {
  if (!FLAGS_ceres_speed_options) return;
  o->hold_crossed_rows = true;
  o->dynamics_by_chain_rule = true;
  o->loose_stages = 4;
  o->linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
}

GaitProblemOptions ProblemOptions() {
  GaitProblemOptions o;
  o.num_intervals = FLAGS_N;
  return o;
}

IpoptGaitSettings IpoptSettings(IpoptHessian hessian) {
  IpoptGaitSettings s;
  s.hessian = hessian;
  s.lbfgs_memory = FLAGS_lbfgs_memory;
  s.mu_strategy = FLAGS_ipopt_mu_strategy;
  s.tol = FLAGS_ipopt_tol;
  s.max_iterations = FLAGS_ipopt_max_iterations;
  s.print_level = FLAGS_ipopt_print_level;
  s.bound_relax_factor = FLAGS_ipopt_bound_relax_factor;
  return s;
}

// One cold start: a fresh GaitProblem (the guess), then the solve, timed
// together.
void RunOnce(const BipedModel& model, bool derivative_test, bool timing_statistics, Row* row) {
  GaitProblemOptions options = ProblemOptions();
  const auto start = Clock::now();
  if (row->is_ipopt) {
    IpoptGaitSettings settings = IpoptSettings(row->hessian);
    if (derivative_test) settings.derivative_test = FLAGS_ipopt_derivative_test;
    settings.print_timing_statistics = timing_statistics;
    GaitProblem problem(model, options);
    const IpoptGaitResult result = SolveGaitWithIpopt(model, settings, &problem);
    row->wall_s.push_back(SecondsSince(start));
    row->iterations.push_back(result.iterations);
    row->part_a_s.push_back(result.evaluation_time_s);
    row->part_b_s.push_back(result.hessian_time_s);
    row->j1 = problem.CostJ1();
    row->violations = problem.Violations();
    row->ok &= result.solved && problem.WithinTolerances(row->violations);
    row->status = result.status;
    row->solution = problem.Variables();
    return;
  }
  ApplySpeedOptions(&options);
  if (!row->ceres.name.empty()) {  // else GaitProblem's default
    options.linear_solver = row->ceres.linear_solver;
    options.sparse_library = row->ceres.sparse_library;
    options.preconditioner = row->ceres.preconditioner;
  }
  GaitProblem problem(model, options);
  const GaitSolveResult result = problem.Solve();
  row->wall_s.push_back(SecondsSince(start));
  row->iterations.push_back(result.total_iterations);
  row->stages.push_back(result.stages.size());
  double evaluation = 0.0, linear = 0.0;
  for (const StageReport& s : result.stages) {
    evaluation += s.summary.jacobian_evaluation_time_in_seconds +
                  s.summary.residual_evaluation_time_in_seconds;
    linear += s.summary.linear_solver_time_in_seconds;
  }
  row->part_a_s.push_back(evaluation);
  row->part_b_s.push_back(linear);
  row->j1 = problem.CostJ1();
  row->violations = problem.Violations();
  row->ok &= result.converged;
  row->status = row->ok ? "converged" : "NOT converged";
  row->solution = problem.Variables();
}

std::string Iterations(const Row& r) {
  char text[64];
  if (r.is_ipopt) {
    std::snprintf(text, sizeof(text), "%.0f", tools::Median(r.iterations));
  } else {
    std::snprintf(text, sizeof(text), "%.0f (%.0f stages)", tools::Median(r.iterations),
                  tools::Median(r.stages));
  }
  return text;
}

std::string Breakdown(const Row& r) {
  const double total = tools::Median(r.wall_s);
  const double a = tools::Median(r.part_a_s);
  const double b = tools::Median(r.part_b_s);
  char line[256];
  if (r.is_ipopt) {
    std::snprintf(line, sizeof(line),
                  "%s: %s; our callbacks %.3f s (%.0f %%), of which the Hessian %.3f s "
                  "(%.0f %%); IPOPT itself (MUMPS, steps) %.3f s",
                  r.solver.c_str(), r.status.c_str(), a, 100 * a / total, b, 100 * b / total,
                  total - a);
  } else {
    std::snprintf(line, sizeof(line),
                  "%s: %s; residuals and Jacobians %.3f s (%.0f %%), linear solver %.3f s "
                  "(%.0f %%)",
                  r.solver.c_str(), r.status.c_str(), a, 100 * a / total, b, 100 * b / total);
  }
  return line;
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
                r.solver.c_str(), tools::Median(r.wall_s),
                *std::min_element(r.wall_s.begin(), r.wall_s.end()),
                *std::max_element(r.wall_s.begin(), r.wall_s.end()), Iterations(r).c_str(),
                r.j1, v.dynamics_nm(), std::max(v.periodicity(), v.final_posture),
                v.joint_rate_radps(), v.foot_height_m(), std::max(v.q_box(), v.u_box), std::abs(r.j1 - reference) / reference,
                r.ok ? "yes" : "NO");
  }
  std::printf("\nJ1_ref: the first row's J1.  Violations by GaitProblem::Violations(); "
              "tolerances: dynamics 1e-6 N*m, periodicity 1e-8, inequalities 1e-8.\n");
  std::printf("\nwhere the time goes (medians):\n");
  for (const Row& r : rows) std::printf("  %s\n", Breakdown(r).c_str());
}

const char* HessianName(IpoptHessian hessian) {
  switch (hessian) {
    case IpoptHessian::kExact: return "exact Hessian";
    case IpoptHessian::kDifferencedJets: return "Hessian by differenced Jets";
    case IpoptHessian::kLimitedMemory: return "L-BFGS";
  }
  return "unknown";
}

std::string DefaultCeresName() {
  GaitProblemOptions o;
  ApplySpeedOptions(&o);
  std::string name = ceres::LinearSolverTypeToString(o.linear_solver);
  if (o.linear_solver == ceres::SPARSE_SCHUR ||
      o.linear_solver == ceres::SPARSE_NORMAL_CHOLESKY) {
    name += std::string("/") + ceres::SparseLinearAlgebraLibraryTypeToString(o.sparse_library);
  }
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return (FLAGS_ceres_speed_options ? "speed options (" : "default (") + name + ")";
}

// --quick's summary: Ceres' default path against IPOPT with exact Hessians.
// True if their J1 agree to kQuickSameJ1Relative.
bool PrintQuickSummary(const Row& ceres, const Row& ipopt) {
  const double ceres_s = tools::Median(ceres.wall_s), ipopt_s = tools::Median(ipopt.wall_s);
  std::printf("\nquick: %s: median %.3f s, %s iterations, J1 %.10f, tolerances %s\n",
              ceres.solver.c_str(), ceres_s, Iterations(ceres).c_str(), ceres.j1,
              ceres.ok ? "met" : "NOT met");
  std::printf("quick: %s: median %.3f s, %s iterations, J1 %.10f, tolerances %s\n",
              ipopt.solver.c_str(), ipopt_s, Iterations(ipopt).c_str(), ipopt.j1,
              ipopt.ok ? "met" : "NOT met");
  const double difference = std::abs(ceres.j1 - ipopt.j1) / ipopt.j1;
  const bool same = difference <= kQuickSameJ1Relative;
  std::printf("quick: |J1_Ceres - J1_IPOPT| / J1_IPOPT = %.1e (%s %.0e); IPOPT / Ceres time "
              "= %.2f\n",
              difference, same ? "<=" : "NOT <=", kQuickSameJ1Relative, ipopt_s / ceres_s);
  return same;
}

void ValidateFlags() {
  if (FLAGS_repetitions < 1) tools::FlagError("repetitions", "must be >= 1");
  if (FLAGS_quick) {
    for (const char* flag : {"ceres", "ipopt_hessians", "check_minima"}) {
      if (!gflags::GetCommandLineFlagInfoOrDie(flag).is_default) {
        tools::FlagError(flag, "is fixed by --quick (the default Ceres path, IPOPT exact)");
      }
    }
  }
  if (FLAGS_N < 4 || FLAGS_N % 2 != 0) {
    tools::FlagError("N", "must be even and >= 4, got " + std::to_string(FLAGS_N));
  }
  if (FLAGS_lbfgs_memory < 1) tools::FlagError("lbfgs_memory", "must be >= 1");
  if (FLAGS_ipopt_mu_strategy != "adaptive" && FLAGS_ipopt_mu_strategy != "monotone") {
    tools::FlagError("ipopt_mu_strategy", "must be adaptive or monotone");
  }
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
  if (const std::optional<OptionError> error = ProblemOptions().Validate()) {
    tools::FlagError(error->field == "num_intervals" ? "N" : error->field, error->message);
  }
}

std::vector<std::pair<IpoptHessian, std::string>> IpoptRowsFromFlag() {
  std::vector<std::pair<IpoptHessian, std::string>> rows;
  if (FLAGS_quick) return {{IpoptHessian::kExact, "exact Hessian"}};
  for (const std::string& name : SplitList(FLAGS_ipopt_hessians)) {
    if (name == "exact") {
      rows.emplace_back(IpoptHessian::kExact, "exact Hessian");
    } else if (name == "differenced_jets") {
      rows.emplace_back(IpoptHessian::kDifferencedJets, "Hessian by differenced Jets");
    } else if (name == "lbfgs") {
      rows.emplace_back(IpoptHessian::kLimitedMemory,
                        "L-BFGS (memory " + std::to_string(FLAGS_lbfgs_memory) + ")");
    } else {
      tools::FlagError("ipopt_hessians",
                       "unknown '" + name + "' (exact, differenced_jets, lbfgs)");
    }
  }
  return rows;
}

std::vector<CeresSetting> CeresSettingsFromFlag() {
  if (FLAGS_quick) return {CeresSetting()};  // no name: GaitProblem's default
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
    tools::FlagError("ipopt_hessians", "is empty and --ceres=none: nothing to run");
  }
  std::printf("gait problem of Table 2, N = %d, %d cold starts per solver; %u hardware "
              "threads, load average at start %s\n",
              FLAGS_N, FLAGS_repetitions, std::thread::hardware_concurrency(),
              LoadAverage().c_str());
  std::fflush(stdout);

  const BipedModel model;
  std::vector<Row> rows;
  for (const auto& [hessian, name] : ipopt_rows) {
    Row row;
    row.solver = "IPOPT, " + name;
    row.is_ipopt = true;
    row.hessian = hessian;
    rows.push_back(row);
  }
  for (const CeresSetting& s : ceres_settings) {
    Row row;
    row.solver = "Ceres, " + (s.name.empty() ? DefaultCeresName() : s.name);
    row.ceres = s;
    rows.push_back(row);
  }
  // Round robin, one cold start of every row per round: a burst of load from
  // the machine's other users then spreads over the rows instead of landing
  // on one.
  for (int r = 0; r < FLAGS_repetitions; ++r) {
    for (size_t k = 0; k < rows.size(); ++k) {
      RunOnce(model, r == 0 && k == 0, r == 0 && FLAGS_ipopt_timing_statistics, &rows[k]);
    }
  }
  PrintTable(rows);
  bool all_ok = true;
  if (FLAGS_quick) all_ok &= PrintQuickSummary(rows.back(), rows.front());

  if (FLAGS_check_minima && !FLAGS_quick && !ceres_settings.empty()) {
    const IpoptHessian hessian =
        ipopt_rows.empty() ? IpoptHessian::kDifferencedJets : ipopt_rows[0].first;
    std::printf("\nIPOPT (%s) started from each Ceres solution:\n", HessianName(hessian));
    for (const Row& row : rows) {
      if (row.is_ipopt) continue;
      GaitProblem problem(model, ProblemOptions());
      problem.SetVariables(row.solution);
      const double j1_ceres = problem.CostJ1();
      const IpoptGaitResult result = SolveGaitWithIpopt(model, IpoptSettings(hessian), &problem);
      const double j1 = problem.CostJ1();
      const bool same = std::abs(j1 - j1_ceres) <= kSameMinimumRelative * j1_ceres;
      std::printf("  %-36s J1 %.8f -> %.8f in %3d iterations (%s, tolerances %s): %s\n",
                  row.ceres.name.c_str(), j1_ceres, j1, result.iterations,
                  result.status.c_str(),
                  problem.WithinTolerances(problem.Violations()) ? "met" : "NOT met",
                  same ? "a local minimum" : "NOT a local minimum (IPOPT moved on)");
    }
  }
  std::printf("\nload average at end %s\n", LoadAverage().c_str());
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
