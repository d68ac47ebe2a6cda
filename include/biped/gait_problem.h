// Offline gait optimization (the paper's §3.1, eq. 11-26) as a Ceres
// least-squares problem.  This class is the only place where the residuals of
// residuals/ are combined.
//
// Decision variables: q(j), j = -1..N (q(-1) the ghost node that eq. 13 needs
// at j = 0; q(N) = qf held constant, eq. 20), u(j), j = 0..N-1 (u1 = 0 held
// constant by a SubsetManifold), and the step duration T.
//
//   min  sum_j  w_j L(x(j), u(j))                      eq. 15-16, as residuals
//   s.t. M(q(j)) qdd(j) + h(q(j), qd(j)) = u(j)        eq. 18  } augmented-
//        x(0) = Delta(x(N))                            eq. 21  } Lagrangian
//        qd_min <= qd(j) <= qd_max                     eq. 22  } penalties,
//        p2v(N/2) >= 0.05, p2v(j) >= 0                 eq. 24  } continuation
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
#include <string>
#include <vector>

#include "biped/bounds.h"
#include "biped/gait.h"
#include "biped/model.h"
#include "ceres/ceres.h"

namespace biped {

// The constraint families of the continuation; each has its own penalty
// weight rho, since their units differ (N*m, rad and rad/s, m).
enum ConstraintFamily { kDynamics = 0, kPeriodicity, kJointRate, kFootHeight, kJointLimit };
constexpr int kNumFamilies = 5;
const char* FamilyName(int family);

// Every parameter of Table 2, and how the problem is solved.
struct GaitProblemOptions {
  // --- The problem (Table 2) ---
  int num_intervals = 50;   // N; even, the clearance node is N/2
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
  // The swing foot's least height at the nodes of the landing half,
  // N/2 < j < N (0 at the nodes before).  With 0 the optimum grazes the
  // ground a few nodes before N (measured: at j = 48), which in continuous
  // time is an impact before the step's end.
  double landing_clearance_m = 0.0;
  double min_duration_s = 0.2;     // eq. 19 (T > 0) as a box
  double max_duration_s = 3.0;

  // --- Continuation (method of multipliers) ---
  // Penalty weights at stage 0, per family.  Roughly 1 / (typical size)^2
  // of each constraint against a cost J1 of order 1: torques of tens of N*m,
  // velocities of a few rad/s, foot heights of centimetres.
  // Large weights from the start lock the first solve into a poor basin
  // (measured: T runs to its lower bound), so the continuation starts soft:
  // these converge for N = 10..100 and vd = 0.3..1.0.
  std::array<double, kNumFamilies> initial_rho = {3e-4, 3e-2, 3e-4, 3.0, 3e-2};
  // Hold T at its guess during the first stage.
  bool hold_duration_first_stage = true;
  // true: the q box as Ceres parameter bounds (with an active set between
  // stages) instead of augmented-Lagrangian residuals.  Slower; kept to
  // reproduce the comparison (see residuals/joint_limit_residual.h).
  bool q_box_as_bounds = false;
  double rho_growth = 10.0;        // factor applied when a family stalls
  // A family "stalls" unless its violation fell below ratio * previous; the
  // multipliers alone converge too slowly here, so the weights grow unless a
  // stage gained two orders of magnitude.
  double stall_ratio = 0.01;
  double max_rho = 1e10;
  int max_stages = 25;
  double dynamics_tolerance_nm = 1e-6;    // ||M qdd + h - u||_inf
  double periodicity_tolerance = 1e-8;    // ||x(0) - Delta(x(N))||_inf
  double inequality_tolerance = 1e-8;     // qd box, clearance, foot height

  // --- Ceres ---
  // SPARSE_SCHUR, as the design asks.  tools/bench_ipopt times every linear
  // solver on the paper's problem (README, "Ceres against IPOPT"): the direct
  // ones reach the same J1 in about the same iterations; SPARSE_NORMAL_CHOLESKY
  // is 8-10 % faster at N = 50 (0.27-0.28 s against 0.31 s, median of 7 cold
  // starts) and about 16 % at N = 100, DENSE_SCHUR 30 % slower, ITERATIVE_SCHUR
  // stalls at the iteration limit and ends at a feasible point that is not a
  // minimum.  The gain is one flag away (optimize_gait
  // --linear_solver=sparse_normal_cholesky) and too small to leave the design.
  ceres::LinearSolverType linear_solver = ceres::SPARSE_SCHUR;
  ceres::SparseLinearAlgebraLibraryType sparse_library = ceres::SUITE_SPARSE;
  ceres::PreconditionerType preconditioner = ceres::JACOBI;  // ITERATIVE_SCHUR only
  int max_iterations_per_stage = 200;
  int num_threads = 1;
  bool log_iterations = false;  // Ceres' per-iteration table on stdout

  // Empty when valid, else what is wrong (naming the option).
  std::string Validate() const;
};

// Largest constraint violations of the current variables.
struct ConstraintViolations {
  double dynamics_nm = 0.0;          // max_j ||M qdd + h - u||_inf, j < N
  double periodicity = 0.0;          // ||x(0) - Delta(x(N))||_inf (rad, rad/s)
  double final_posture = 0.0;        // ||q(N) - qf||_inf
  double joint_rate_radps = 0.0;     // how far any qd(j) leaves its box
  double clearance_m = 0.0;          // max(0, 0.05 - p2v(N/2))
  double foot_below_ground_m = 0.0;  // max_j max(0, h_min(j) - p2v(j)), j = 1..N-1
  double q_box = 0.0;                // (Ceres bounds; 0 unless broken)
  double u_box = 0.0;
  double Inequalities() const;
  // The largest violation within a family.
  double OfFamily(int family) const;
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
  int held_at_bounds = 0;  // joint angles the active set holds on a bound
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

class GaitProblem {
 public:
  GaitProblem(const BipedModel& model, const GaitProblemOptions& options);
  ~GaitProblem();
  GaitProblem(const GaitProblem&) = delete;
  GaitProblem& operator=(const GaitProblem&) = delete;

  // The initial guess the paper's problem starts from: q(j) interpolated
  // linearly from R qf to qf, T = step length / vd, u = 0.
  void InitializeByInterpolation();
  // Adds uniform noise to the current guess (q by +-q_rad, u by +-u_nm, T by a
  // factor 1 +- t_fraction), projected into the bounds.
  void PerturbGuess(unsigned seed, double q_rad, double u_nm, double t_fraction);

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
  // Least swing-foot height at interior node j, 0 < j < N: eq. 24's clearance
  // at N/2, the landing clearance after it, 0 before (docs/conventions.md).
  double MinimumFootHeight(int j) const;
  // The gait file's contents (docs/conventions.md) of the current variables.
  Gait ToGait() const;

  const GaitProblemOptions& options() const { return options_; }
  // The Ceres problem, for tools that time other solver settings.
  ceres::Problem& problem() { return *problem_; }
  ceres::Solver::Options SolverOptions() const;

 private:
  struct Blocks;  // residual functors and their penalties

  void Build();
  double* Q(int j) { return q_[j + 1].data(); }  // j = -1..N
  const double* Q(int j) const { return q_[j + 1].data(); }
  double* U(int j) { return u_[j].data(); }
  const double* U(int j) const { return u_[j].data(); }
  void ProjectIntoBounds();
  // Updates the multipliers from the current constraint values and raises
  // the weights of the families that stalled.
  void UpdatePenalties(const ConstraintViolations& now, const ConstraintViolations& before);
  void SetRho(const std::array<double, kNumFamilies>& rho);
  // The active set: joint angles on a bound whose gradient points out of the
  // box are held there (SubsetManifold) for the next stage; held ones whose
  // gradient points inside are released.  Returns how many are held.
  int UpdateActiveSet();
  void ApplyManifold(int j);

  const BipedModel& model_;
  GaitProblemOptions options_;
  std::vector<std::array<double, kNumJoints>> q_;  // N + 2 nodes, q(-1) first
  std::vector<std::array<double, kNumJoints>> u_;  // N nodes
  double duration_ = 1.0;
  std::array<double, kNumFamilies> rho_ = {};
  std::unique_ptr<Blocks> blocks_;
  std::unique_ptr<ceres::Manifold> torque_manifold_;
  // Bit i of held_[j] holds q_i(j) on its bound; one SubsetManifold per mask.
  std::vector<unsigned> held_;
  std::array<std::unique_ptr<ceres::Manifold>, 1u << kNumJoints> hold_manifolds_;
  std::unique_ptr<ceres::Problem> problem_;
};

// One line per stage for a person to read: stage, weights, violations, cost,
// and Ceres' BriefReport.
std::string FormatStage(const StageReport& stage);

}  // namespace biped

#endif  // BIPED_GAIT_PROBLEM_H_
