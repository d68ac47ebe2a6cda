// Offline gait optimization (the paper's §3.1, eq. 11-26) as a Ceres
// least-squares problem.  The transcription (src/gait_transcription.h) says
// which functor of residuals/ reads which nodes; this class owns the
// variables and the Ceres problem built from it, and runs the continuation.
//
// Decision variables: q(j), j = -1..N (q(-1) the ghost node that eq. 13 needs
// at j = 0; q(N) = qf held constant, eq. 20, and with it q(0) = R qf, the
// position half of eq. 21), u(j), j = 0..N-1 (u1 = 0 held constant by a
// SubsetManifold), and the step duration T.
//
//   min  sum_j  w_j L(x(j), u(j))                      eq. 15-16, as residuals
//   s.t. M(q(j)) qdd(j) + h(q(j), qd(j)) = u(j)        eq. 18  } augmented-
//        x(0) = Delta(x(N))                            eq. 21  } Lagrangian
//        qd_min <= qd(j) <= qd_max                     eq. 22  } penalties,
//        p2v(N/2) >= 0.05, p2v(j) >= 0                 eq. 24  } continuation
//        (options: p2v on the interpolant, touchdown          }
//        speed, f1v margin; GaitProblemOptions)               }
//        q_min <= q(j) <= q_max                        eq. 22  }
//        u_min <= u <= u_max, T_min <= T <= T_max      eq. 19, 23: Ceres bounds
//
// Solve() runs the method of multipliers: each stage is one Ceres solve
// (Levenberg-Marquardt, SPARSE_SCHUR) warm-started from the last; between
// stages the multipliers are updated and the penalty weights raised where a
// constraint family did not improve enough, until every constraint holds to
// its tolerance.
#ifndef BIPED_GAIT_PROBLEM_H_
#define BIPED_GAIT_PROBLEM_H_

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "biped/bounds.h"
#include "biped/gait.h"
#include "biped/model.h"
#include "biped/option_error.h"
#include "ceres/ceres.h"

namespace biped {

// The constraint families of the continuation; each has its own penalty
// weight rho and tolerance, since their units differ (N*m, rad/s, m, rad).
enum ConstraintFamily { kDynamics = 0, kPeriodicity, kJointRate, kFootHeight, kJointLimit };
constexpr int kNumFamilies = 5;
const char* FamilyName(int family);

// Every parameter of Table 2, and how the problem is solved.  Validate()
// states each field's range and why.
struct GaitProblemOptions {
  // --- The problem (Table 2) ---
  int num_intervals = 50;   // N; even (the clearance node is N/2)
  double vd_mps = 0.5;      // desired walking speed
  double wu = 1e-4;         // weight of sum u_i^2
  double wv = 1e2;          // weight of (v - vd)^2
  double wr = 1e-6;         // weight of f1h^2
  double epsilon = 0.36787944117144233;  // discount factor, e^-1
  StateBounds state_bounds;
  TorqueBounds torque_bounds = TorqueBounds::Gait();
  // Pre-impact posture q(N) in relative coordinates (eq. 20).
  Vec5<double> qf = PaperPreImpactPosture(BipedModel());
  double clearance_m = 0.05;       // eq. 24 at N/2
  // The experiments' landing, stated in continuous time (README, "The
  // experiments' gait"; all off by default, the literal problem):
  // the swing foot above the ground also between the nodes, on the gait
  // file's interpolant (InterpolatedFootHeightConstraint), and in the
  // landing half at least min(landing_height_m, landing_slope_mps (T - t)).
  bool clearance_on_interpolant = false;
  double landing_height_m = 0.0;   // needs clearance_on_interpolant
  double landing_slope_mps = 0.0;  // > 0 if landing_height_m > 0
  // The swing foot's downward speed at touchdown (node N) at least this;
  // 0: no bound (TouchdownVelocityConstraint).
  double touchdown_speed_mps = 0.0;
  // The stance foot's normal force f1v(j) >= this at j = 0..N-1; 0: no
  // bound (NormalForceConstraint; PhysicalValidity checks f1v > 0 anyway).
  double min_normal_force_n = 0.0;
  double min_duration_s = 0.2;     // eq. 19 (T > 0) as a box
  double max_duration_s = 3.0;

  // --- Continuation (method of multipliers) ---
  // Penalty weights at stage 0, per family: roughly 1 / (typical size)^2 of
  // each constraint against a J1 of order 1, soft (stiff ones lock the first
  // solve into a poor basin: T runs to its lower bound).  The first stage
  // also holds T at its guess.
  std::array<double, kNumFamilies> initial_rho = {3e-4, 3e-2, 3e-4, 3.0, 3e-2};
  double rho_growth = 10.0;  // factor on the weight of a family that stalls
  // A family stalls unless its violation fell below stall_ratio times the
  // previous stage's.
  double stall_ratio = 0.01;
  double max_rho = 1e10;
  int max_stages = 25;
  // The dynamics rows' Jacobian by the chain rule (DynamicsConstraint::
  // Evaluation::kChainRule): 20 % less time per iteration at N = 50, the same
  // solution up to round-off, but that round-off sends the experiments'
  // N = 200, vd = 0.9 solve to a failure (README, "Speed"); off by default.
  bool dynamics_by_chain_rule = false;
  // An inexact method of multipliers: the first loose_stages stages end when
  // Ceres' relative cost change falls below loose_function_tolerance (their
  // minimizers only shape the trajectory and the multipliers; the later
  // stages' 1e-12 decides the end point).  Measured at N = 50 with 4 stages:
  // 361 -> 307 iterations (paper), 369 -> 316 (experiments), J1 the same to
  // 1e-11, the gait's nodes moved by up to 1e-5 within the tolerances (README,
  // "Speed").  Off by default: the committed gaits are the tight stages'.
  int loose_stages = 0;
  double loose_function_tolerance = 1e-6;
  // Gauss-Newton's model omits an inequality row that is inactive at the
  // current point, so a step that crosses one (the swing foot's height, for
  // the most part) is rejected, the trust region shrinks a thousandfold and
  // grows back, again and again.  With this on, a rejected step that crossed
  // rows ends the Ceres solve; the crossed rows are held as equalities for
  // one step (Penalty::HoldCrossedRows) and released, and the stage goes on
  // from the trust region radius it had.  Measured at N = 50 (README,
  // "Speed"): 356 -> 249 iterations, -17 % time (paper), 369 -> 313, -4 %
  // (experiments), J1 the same to 1e-10; at vd >= 0.85 on the experiments'
  // problem other, lower optima and slower solves (a restart per crossing).
  // Off by default.
  bool hold_crossed_rows = false;
  double dynamics_tolerance_nm = 1e-6;    // ||M qdd + h - u||_inf
  double periodicity_tolerance = 1e-8;    // eq. 20-21, rad and rad/s
  double inequality_tolerance = 1e-8;     // qd box, foot height, q box

  // --- Ceres ---
  // SPARSE_SCHUR, as the design asks (README, "Ceres against IPOPT": the
  // other direct solvers measured within 10-30 %).
  ceres::LinearSolverType linear_solver = ceres::SPARSE_SCHUR;
  ceres::SparseLinearAlgebraLibraryType sparse_library = ceres::SUITE_SPARSE;
  ceres::PreconditionerType preconditioner = ceres::JACOBI;  // ITERATIVE_SCHUR only
  int max_iterations_per_stage = 200;
  int num_threads = 1;
  bool log_iterations = false;  // Ceres' per-iteration table on stdout

  // The first invalid field, or nothing.
  std::optional<OptionError> Validate() const;
};

// Uniform noise on an initial guess: q(j) by +-q_rad, u(j) by +-u_nm, T by a
// factor 1 +- t_fraction.
struct GuessPerturbation {
  unsigned seed = 0;
  double q_rad = 0.05;      // in [0, 1]: Table 2's box is 0.8 rad wide
  double u_nm = 10.0;       // in [0, 500], Table 2's torque limit
  double t_fraction = 0.1;  // in [0, 0.9]: T stays > 0
  std::optional<OptionError> Validate() const;
};

// Least swing-foot height at interior node j, 0 < j < N: eq. 24's clearance
// at N/2, 0 at the others (docs/conventions.md).
double MinimumFootHeight(const GaitProblemOptions& options, int j);

// Largest constraint violations of the current variables, per family (in its
// unit, >= 0), and the checks that are not residuals of the problem.
struct ConstraintViolations {
  std::array<double, kNumFamilies> family = {};
  double final_posture = 0.0;  // ||q(N) - qf||_inf (eq. 20)
  double clearance_m = 0.0;    // eq. 24 alone: max(0, 0.05 - p2v(N/2))
  double u_box = 0.0;          // Ceres bounds: 0 unless broken

  double dynamics_nm() const { return family[kDynamics]; }
  double periodicity() const { return family[kPeriodicity]; }
  double joint_rate_radps() const { return family[kJointRate]; }
  double foot_height_m() const { return family[kFootHeight]; }
  double q_box() const { return family[kJointLimit]; }
  // The largest violation of any inequality (rad/s, m, rad, N*m).
  double Inequalities() const;
};

// Checks of the impact and contact assumptions at the solution.
struct PhysicalValidity {
  double min_normal_force_n = 0.0;      // min_j f1v(j), j < N
  double max_friction_ratio = 0.0;      // max_j |f1h(j)| / f1v(j)
  Vec2<double> impact_impulse_ns = Vec2<double>::Zero();  // on the new stance foot
  double impact_friction_ratio = 0.0;   // |impulse x| / impulse y
  Vec2<double> old_stance_foot_velocity_mps = Vec2<double>::Zero();  // just after impact
  // f1v > 0 at every node, impulse y > 0, old stance foot moving up.
  bool Holds() const;
};

struct StageReport {
  int stage = 0;
  std::array<double, kNumFamilies> rho = {};
  ceres::Solver::Summary summary;
  ConstraintViolations violations;
  double cost_j1 = 0.0;
};

// The decision variables in the layout of the class comment, for another
// solver of the same problem (tools/bench_ipopt): it starts from Variables()
// and hands its solution back through SetVariables(), so that Violations()
// and CostJ1() measure both solvers' solutions alike.
struct GaitVariables {
  std::vector<Vec5<double>> q;  // N + 2 nodes, q(-1) first: q[j + 1] is q(j)
  std::vector<Vec5<double>> u;  // N nodes, u(0..N-1)
  double duration_s = 0.0;      // T
};

struct GaitSolveResult {
  bool converged = false;  // every tolerance met
  std::vector<StageReport> stages;
  int total_iterations = 0;
  double wall_time_s = 0.0;
};

// The continuation's state at the end of a solve: the penalty weight of every
// family and the multipliers of every constraint block (in the
// transcription's order).  A warm start from a neighbouring solution's state
// (GaitProblem::SetPenaltyState) begins where that solve ended, instead of
// with soft weights and zero multipliers that walk away from the start.
struct GaitPenaltyState {
  int num_intervals = 0;
  std::array<double, kNumFamilies> rho = {};
  std::vector<std::vector<double>> multipliers;  // one list per constraint block
};

struct GaitVariable;  // src/gait_transcription.h

class GaitProblem {
 public:
  // The options must be valid (Validate(); CHECK).
  GaitProblem(const BipedModel& model, const GaitProblemOptions& options);
  ~GaitProblem();
  GaitProblem(const GaitProblem&) = delete;
  GaitProblem& operator=(const GaitProblem&) = delete;

  // The initial guess the paper's problem starts from: q(j) interpolated
  // linearly from R qf to qf, T = step length / vd, u = 0.
  void InitializeByInterpolation();
  // The guess from another grid's solution (a coarser N, say): q(j) and u(j)
  // from the gait's interpolant (InterpolateGait) at this grid's node times,
  // q(-1) from q(1) and qd(0) by eq. 13, T the gait's; q(0) and q(N) stay
  // the constants R qf and qf.
  void InitializeFromGait(const Gait& gait);
  // The same at another step duration (a neighbouring speed's gait with T
  // scaled by the ratio of the speeds, say): q(j) and u(j) at equal phase
  // j / N, q(-1) from the gait's qd(0) at equal phase (q(1) - 2 (gait.T / N)
  // qd(0)), T = duration_s (clamped into the bounds).  duration_s > 0 (CHECK).
  void InitializeFromGait(const Gait& gait, double duration_s);
  // Adds uniform noise to the current guess, projected into the bounds.  The
  // perturbation must be valid (CHECK).
  void PerturbGuess(const GuessPerturbation& perturbation);

  // The penalty weights and multipliers now (after Solve(): where the
  // continuation ended).
  GaitPenaltyState PenaltyState() const;
  // Starts the next Solve() from this state: its weights and multipliers, and
  // T free from the first stage (the guess is a solution's neighbour, not the
  // plain interpolation).  The state must come from a problem with the same
  // constraint blocks (the same options but vd, say): the same N, block count
  // and row counts (CHECK).
  void SetPenaltyState(const GaitPenaltyState& state);

  GaitSolveResult Solve(const std::function<void(const StageReport&)>& on_stage = {});

  ConstraintViolations Violations() const;
  PhysicalValidity Validity() const;
  bool WithinTolerances(const ConstraintViolations& v) const;
  // J1 of eq. 15 at the current variables.
  double CostJ1() const;
  double duration_s() const { return duration_; }
  double StepLength() const;
  GaitVariables Variables() const;
  // Replaces the variables.  q(0) = R qf and q(N) = qf are constants of the
  // problem (eq. 20-21): the new ones must equal them (CHECK).  The penalty
  // weights and multipliers are left as they are.
  void SetVariables(const GaitVariables& variables);
  // The gait file's contents (docs/conventions.md) of the current variables.
  Gait ToGait() const;

  const GaitProblemOptions& options() const { return options_; }
  ceres::Solver::Options SolverOptions() const;

 private:
  struct Blocks;  // the transcription and the penalties of its blocks

  void Build();
  // The parameter blocks of the transcription's variables (gait_transcription.h).
  std::vector<double*> Pointers(const std::vector<GaitVariable>& variables) const;
  double* Q(int j) { return q_[j + 1].data(); }  // j = -1..N
  const double* Q(int j) const { return q_[j + 1].data(); }
  double* U(int j) { return u_[j].data(); }
  const double* U(int j) const { return u_[j].data(); }
  void ProjectIntoBounds();
  // Updates the multipliers from the current constraint values and raises
  // the weights of the families that stalled.
  // One stage's Ceres solve (hold_crossed_rows: a series of them, their
  // iterations and times summed into *summary).
  void SolveStage(const ceres::Solver::Options& options, ceres::Solver::Summary* summary);
  void UpdatePenalties(const ConstraintViolations& now, const ConstraintViolations& before);
  void SetRho(const std::array<double, kNumFamilies>& rho);

  const BipedModel& model_;
  GaitProblemOptions options_;
  std::vector<std::array<double, kNumJoints>> q_;  // N + 2 nodes, q(-1) first
  std::vector<std::array<double, kNumJoints>> u_;  // N nodes
  double duration_ = 1.0;
  std::array<double, kNumFamilies> rho_ = {};
  bool warm_penalties_ = false;  // SetPenaltyState() before the next Solve()
  std::unique_ptr<Blocks> blocks_;
  std::unique_ptr<ceres::Manifold> torque_manifold_;
  std::unique_ptr<ceres::Problem> problem_;
};

// One line per stage for a person to read: stage, weights, violations, cost,
// and Ceres' BriefReport.
std::string FormatStage(const StageReport& stage);

}  // namespace biped

#endif  // BIPED_GAIT_PROBLEM_H_
