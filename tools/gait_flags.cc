// The gait problem's flags (optimize_gait, bench_gait): Table 2 and how it is
// solved, so that one flagfile (data/paper_gait.flags,
// data/experiment_gait.flags) states the problem for every tool.
#include "gait_flags.h"

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gflags/gflags.h"
#include "glog/logging.h"
#include "tool_common.h"

// Table 2 (the defaults are the paper's; data/paper_gait.flags lists them).
DEFINE_int32(N, 50, "number of intervals N, even, in [4, 2000] (the clearance node is N/2)");
DEFINE_double(vd, 0.5, "desired walking speed vd, m/s, in (0, 5]");
DEFINE_double(wu, 1e-4,
              "weight wu of the squared torques (>= 1e-6: below it the torques are not "
              "unique)");
DEFINE_double(wv, 1e2, "weight wv of the squared speed error (>= 0)");
DEFINE_double(wr, 1e-6, "weight wr of the squared horizontal ground reaction (>= 0)");
DEFINE_double(epsilon, std::exp(-1.0), "discount factor epsilon, in (0, 1)");
DEFINE_string(qf, "0.32,0.25,0.09,-0.32,-0.25",
              "pre-impact posture as Table 2 lists it: absolute link angles "
              "theta1..theta5 (rad); theta5 is recomputed so that the swing foot touches "
              "the ground");
DEFINE_string(x_min, "-0.8,-0.8,-0.8,-0.8,0,-5,-5,-5,-5,-5",
              "lower bounds of x = (q1..q5 [rad, relative], qd1..qd5 [rad/s])");
DEFINE_string(x_max, "0.8,0,0.8,0.8,0.8,5,5,5,5,5",
              "upper bounds of x = (q1..q5 [rad, relative], qd1..qd5 [rad/s])");
DEFINE_string(u_min, "0,-500,-500,-500,-500",
              "lower torque bounds u1..u5 (N*m); u_min = u_max holds a torque constant");
DEFINE_string(u_max, "0,500,500,500,500", "upper torque bounds u1..u5 (N*m)");
DEFINE_double(clearance_m, 0.05, "foot clearance p2v(N/2), m, in [0, 1] (eq. 24)");
// The experiments' landing (README, "The experiments' gait"; off by default,
// as in the literal problem; data/experiment_gait.flags sets them).
DEFINE_bool(clearance_on_interpolant, false,
            "keep the swing foot above the ground also between the nodes, at 4 samples per "
            "interval of the gait file's interpolant");
DEFINE_double(landing_height_m, 0.0,
              "least swing-foot height on the interpolant in the landing half, "
              "min(landing_height_m, landing_slope_mps * (T - t)), m, in [0, 1]; needs "
              "--clearance_on_interpolant");
DEFINE_double(landing_slope_mps, 0.0,
              "slope of that least height towards touchdown, m/s, in [0, 10] (> 0 with a "
              "landing height)");
DEFINE_double(touchdown_speed_mps, 0.0,
              "least downward speed of the swing foot at touchdown (node N), m/s, in [0, 10]; "
              "0: no bound");
DEFINE_double(min_normal_force_n, 0.0,
              "least normal force f1v on the stance foot at the nodes 0..N-1, N, in [0, 1000]; "
              "0: no bound (f1v > 0 is checked anyway)");
DEFINE_double(T_min_s, 0.2, "lower bound of the step duration T, s, in (0, 100)");
DEFINE_double(T_max_s, 3.0, "upper bound of the step duration T, s, in (T_min, 100]");

// How it is solved.
DEFINE_int32(max_stages, 25, "most continuation stages (Ceres solves), in [1, 1000]");
DEFINE_int32(max_iterations, 200, "most Levenberg-Marquardt iterations per stage, in [1, 1e5]");
DEFINE_double(initial_rho_scale, 1.0,
              "factor on every family's initial penalty weight (dynamics 3e-4, periodicity "
              "3e-2, joint rates 3e-4, foot height 3, joint limits 3e-2; > 0)");
DEFINE_bool(dynamics_by_chain_rule, false,
            "the dynamics rows' Jacobian by the chain rule over Jets of (q, qd): faster per "
            "iteration, another round-off");
DEFINE_int32(loose_stages, 0,
             "the first stages that end at Ceres' relative cost change "
             "--loose_function_tolerance (an inexact method of multipliers), in [0, 1000]");
DEFINE_double(loose_function_tolerance, 1e-6,
              "relative cost change that ends one of the first --loose_stages stages, in "
              "[1e-12, 1) (the later stages': 1e-12)");
DEFINE_bool(hold_crossed_rows, false,
            "a rejected step that crossed inactive inequality rows ends the Ceres solve; "
            "the rows are held as equalities for one step, then released (fewer iterations "
            "on the paper's problem, other optima at high speed)");
DEFINE_double(rho_growth, 10.0, "factor on a penalty weight whose family stalls (> 1)");
DEFINE_string(linear_solver, "sparse_schur",
              "Ceres linear solver: sparse_schur, sparse_normal_cholesky, dense_schur, "
              "iterative_schur, dense_qr, dense_normal_cholesky");
DEFINE_string(sparse_library, "suite_sparse",
              "sparse backend: suite_sparse, cx_sparse, eigen_sparse");
DEFINE_int32(num_threads, 1, "threads for Ceres, in [1, 256]");

namespace biped {
namespace tools {

namespace {

std::vector<double> ParseListFlag(const char* name, const std::string& text, int count) {
  std::vector<double> values;
  std::string why;
  if (!ParseFiniteList(text, count, &values, &why)) FlagError(name, why);
  return values;
}

}  // namespace

// The flag of each GaitProblemOptions / GuessPerturbation field that can be
// wrong.
const char* FlagOfGaitField(const std::string& field) {
  static const std::map<std::string, const char*> flags = {
      {"num_intervals", "N"},        {"vd_mps", "vd"},
      {"wu", "wu"},                  {"wv", "wv"},
      {"wr", "wr"},                  {"epsilon", "epsilon"},
      {"q_min", "x_min"},            {"qd_min", "x_min"},
      {"u_min", "u_min"},            {"qf", "qf"},
      {"clearance_m", "clearance_m"},
      {"landing_height_m", "landing_height_m"}, {"landing_slope_mps", "landing_slope_mps"},
      {"touchdown_speed_mps", "touchdown_speed_mps"},
      {"min_normal_force_n", "min_normal_force_n"},
      {"min_duration_s", "T_min_s"}, {"max_duration_s", "T_max_s"}, {"initial_rho", "initial_rho_scale"},
      {"rho_growth", "rho_growth"}, {"loose_stages", "loose_stages"},
      {"loose_function_tolerance", "loose_function_tolerance"},  {"max_stages", "max_stages"},
      {"max_iterations_per_stage", "max_iterations"}, {"num_threads", "num_threads"},
      {"q_rad", "perturb_q_rad"},    {"u_nm", "perturb_u_nm"},
      {"t_fraction", "perturb_t_fraction"}};
  const auto it = flags.find(field);
  CHECK(it != flags.end()) << "no flag for option " << field;
  return it->second;
}

GaitProblemOptions GaitOptionsFromFlags(const BipedModel& model) {
  GaitProblemOptions o;
  o.num_intervals = FLAGS_N;
  o.vd_mps = FLAGS_vd;
  o.wu = FLAGS_wu;
  o.wv = FLAGS_wv;
  o.wr = FLAGS_wr;
  o.epsilon = FLAGS_epsilon;
  o.clearance_m = FLAGS_clearance_m;
  o.clearance_on_interpolant = FLAGS_clearance_on_interpolant;
  o.landing_height_m = FLAGS_landing_height_m;
  o.landing_slope_mps = FLAGS_landing_slope_mps;
  o.touchdown_speed_mps = FLAGS_touchdown_speed_mps;
  o.min_normal_force_n = FLAGS_min_normal_force_n;
  o.min_duration_s = FLAGS_T_min_s;
  o.max_duration_s = FLAGS_T_max_s;
  const std::vector<double> x_min = ParseListFlag("x_min", FLAGS_x_min, 2 * kNumJoints);
  const std::vector<double> x_max = ParseListFlag("x_max", FLAGS_x_max, 2 * kNumJoints);
  const std::vector<double> u_min = ParseListFlag("u_min", FLAGS_u_min, kNumJoints);
  const std::vector<double> u_max = ParseListFlag("u_max", FLAGS_u_max, kNumJoints);
  for (int i = 0; i < kNumJoints; ++i) {
    o.state_bounds.q_min(i) = x_min[i];
    o.state_bounds.q_max(i) = x_max[i];
    o.state_bounds.qd_min(i) = x_min[kNumJoints + i];
    o.state_bounds.qd_max(i) = x_max[kNumJoints + i];
    o.torque_bounds.u_min(i) = u_min[i];
    o.torque_bounds.u_max(i) = u_max[i];
  }
  const std::vector<double> theta = ParseListFlag("qf", FLAGS_qf, kNumJoints);
  if (!PreImpactPostureFromAbsoluteAngles(model, Vec5<double>(theta.data()), &o.qf)) {
    FlagError("qf", "no swing-calf angle puts the swing foot on the ground");
  }
  o.max_stages = FLAGS_max_stages;
  o.max_iterations_per_stage = FLAGS_max_iterations;
  for (double& rho : o.initial_rho) rho *= FLAGS_initial_rho_scale;
  o.rho_growth = FLAGS_rho_growth;
  o.dynamics_by_chain_rule = FLAGS_dynamics_by_chain_rule;
  o.loose_stages = FLAGS_loose_stages;
  o.loose_function_tolerance = FLAGS_loose_function_tolerance;
  o.hold_crossed_rows = FLAGS_hold_crossed_rows;
  o.num_threads = FLAGS_num_threads;
  if (!ceres::StringToLinearSolverType(FLAGS_linear_solver, &o.linear_solver)) {
    FlagError("linear_solver", "unknown solver '" + FLAGS_linear_solver + "'");
  }
  if (!ceres::StringToSparseLinearAlgebraLibraryType(FLAGS_sparse_library, &o.sparse_library)) {
    FlagError("sparse_library", "unknown library '" + FLAGS_sparse_library + "'");
  }
  if (const std::optional<OptionError> error = o.Validate()) {
    FlagError(FlagOfGaitField(error->field), error->message);
  }
  return o;
}

}  // namespace tools
}  // namespace biped
