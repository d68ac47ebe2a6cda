#include "biped/gait_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "glog/logging.h"
#include "residuals/discretization.h"
#include "residuals/dynamics_residual.h"
#include "residuals/friction_cost.h"
#include "residuals/joint_limit_residual.h"
#include "residuals/joint_rate_bound_residual.h"
#include "residuals/periodicity_residual.h"
#include "residuals/speed_cost.h"
#include "residuals/swing_foot_height_residual.h"
#include "residuals/torque_cost.h"

namespace biped {

std::string GaitProblemOptions::Validate() const {
  // Eq. 21 reads q(N-2), q(N-1) besides q(0), q(1): at N = 2 they coincide,
  // which Ceres rejects (duplicate parameter blocks in one residual).
  if (num_intervals < 4) return "N must be >= 4";
  if (num_intervals % 2 != 0) return "N must be even (the clearance node is N/2)";
  if (!(vd_mps > 0.0)) return "vd must be > 0";
  if (!(epsilon > 0.0 && epsilon < 1.0)) return "epsilon must be in (0, 1)";
  if (!(wu >= 0.0) || !(wv >= 0.0) || !(wr >= 0.0)) return "weights must be >= 0";
  for (int i = 0; i < kNumJoints; ++i) {
    const std::string joint = std::to_string(i + 1);
    if (!(state_bounds.q_min(i) <= state_bounds.q_max(i))) {
      return "q_min(" + joint + ") is above q_max(" + joint + ")";
    }
    if (!(state_bounds.qd_min(i) <= state_bounds.qd_max(i))) {
      return "qd_min(" + joint + ") is above qd_max(" + joint + ")";
    }
    if (!(torque_bounds.u_min(i) <= torque_bounds.u_max(i))) {
      return "u_min(" + joint + ") is above u_max(" + joint + ")";
    }
  }
  if (!(min_duration_s > 0.0 && min_duration_s < max_duration_s)) {
    return "need 0 < T_min < T_max";
  }
  if (!(clearance_m >= 0.0)) return "clearance must be >= 0";
  if (!state_bounds.Contains(qf, Vec5<double>::Zero())) return "qf is outside the q box";
  for (const double rho : initial_rho) {
    if (!(rho > 0.0)) return "initial penalty weights must be > 0";
  }
  if (!(rho_growth > 1.0)) return "the penalty growth factor must be > 1";
  return "";
}

const char* FamilyName(int family) {
  switch (family) {
    case kDynamics: return "dynamics";
    case kPeriodicity: return "periodicity";
    case kJointRate: return "joint rate";
    case kFootHeight: return "foot height";
    case kJointLimit: return "joint limit";
  }
  return "unknown";
}

double ConstraintViolations::Inequalities() const {
  return std::max({joint_rate_radps, clearance_m, foot_below_ground_m, q_box, u_box});
}

double ConstraintViolations::OfFamily(int family) const {
  switch (family) {
    case kDynamics: return dynamics_nm;
    case kPeriodicity: return periodicity;
    case kJointRate: return joint_rate_radps;
    case kFootHeight: return std::max(clearance_m, foot_below_ground_m);
    case kJointLimit: return q_box;
  }
  LOG(FATAL) << "unknown family " << family;
  return 0.0;
}

bool PhysicalValidity::Holds() const {
  return min_normal_force_n > 0.0 && impact_impulse_ns(1) > 0.0 &&
         old_stance_foot_velocity_mps(1) > 0.0;
}

// The residual functors (owned by their cost functions, owned by the
// problem) and the penalties they read.
struct GaitProblem::Blocks {
  std::vector<std::unique_ptr<DynamicsResidual::PenaltyType>> dynamics_penalty;
  std::vector<const DynamicsResidual*> dynamics;
  std::unique_ptr<PeriodicityResidual::PenaltyType> periodicity_penalty;
  const PeriodicityResidual* periodicity = nullptr;
  std::vector<std::unique_ptr<JointRateBoundResidual::PenaltyType>> rate_penalty;
  std::vector<const JointRateBoundResidual*> rate;  // nodes 0..N
  std::vector<std::unique_ptr<SwingFootHeightResidual::PenaltyType>> height_penalty;
  std::vector<const SwingFootHeightResidual*> height;  // nodes 1..N-1
  std::vector<std::unique_ptr<JointLimitResidual::PenaltyType>> limit_penalty;
  std::vector<const JointLimitResidual*> limit;  // nodes 1..N-1 (unless bounds)
  std::vector<ceres::ResidualBlockId> cost_blocks;
};

GaitProblem::GaitProblem(const BipedModel& model, const GaitProblemOptions& options)
    : model_(model), options_(options) {
  const std::string invalid = options_.Validate();
  CHECK(invalid.empty()) << invalid;
  q_.resize(options_.num_intervals + 2);
  u_.resize(options_.num_intervals);
  held_.assign(options_.num_intervals + 2, 0u);
  InitializeByInterpolation();
  Build();
}

GaitProblem::~GaitProblem() = default;

void GaitProblem::InitializeByInterpolation() {
  const int n = options_.num_intervals;
  const Vec5<double> q_start = BipedModel::Relabel(options_.qf);
  for (int j = -1; j <= n; ++j) {
    // j = -1 extrapolates the line: the ghost node of eq. 13.
    const Vec5<double> q = q_start + (double(j) / n) * (options_.qf - q_start);
    Eigen::Map<Vec5<double>>(Q(j)) = q;
  }
  for (auto& u : u_) u.fill(0.0);
  duration_ = std::clamp(StepLength() / options_.vd_mps, options_.min_duration_s,
                         options_.max_duration_s);
  ProjectIntoBounds();
}

void GaitProblem::PerturbGuess(unsigned seed, double q_rad, double u_nm, double t_fraction) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int n = options_.num_intervals;
  for (int j = 1; j < n; ++j) {  // q(0) = R qf and q(N) = qf stay
    for (int i = 0; i < kNumJoints; ++i) Q(j)[i] += q_rad * unit(rng);
  }
  for (int i = 0; i < kNumJoints; ++i) Q(-1)[i] += q_rad * unit(rng);
  for (auto& u : u_) {
    for (int i = 0; i < kNumJoints; ++i) u[i] += u_nm * unit(rng);
  }
  duration_ *= 1.0 + t_fraction * unit(rng);
  ProjectIntoBounds();
}

void GaitProblem::ProjectIntoBounds() {
  const StateBounds& sb = options_.state_bounds;
  const TorqueBounds& tb = options_.torque_bounds;
  for (int j = 0; j <= options_.num_intervals; ++j) {
    for (int i = 0; i < kNumJoints; ++i) Q(j)[i] = std::clamp(Q(j)[i], sb.q_min(i), sb.q_max(i));
  }
  for (auto& u : u_) {
    for (int i = 0; i < kNumJoints; ++i) u[i] = std::clamp(u[i], tb.u_min(i), tb.u_max(i));
  }
  duration_ = std::clamp(duration_, options_.min_duration_s, options_.max_duration_s);
}

double GaitProblem::StepLength() const {
  return model_.Position(Point::kSwingFoot, Vec5<double>(options_.qf))(0);
}

GaitVariables GaitProblem::Variables() const {
  const int n = options_.num_intervals;
  GaitVariables v;
  for (int j = -1; j <= n; ++j) v.q.push_back(ToVec5(Q(j)));
  for (int j = 0; j < n; ++j) v.u.push_back(ToVec5(U(j)));
  v.duration_s = duration_;
  return v;
}

void GaitProblem::SetVariables(const GaitVariables& variables) {
  const int n = options_.num_intervals;
  CHECK_EQ(static_cast<int>(variables.q.size()), n + 2) << "q(-1..N) expected";
  CHECK_EQ(static_cast<int>(variables.u.size()), n) << "u(0..N-1) expected";
  CHECK(variables.q[1] == ToVec5(Q(0))) << "q(0) is the constant R qf (eq. 21)";
  CHECK(variables.q[n + 1] == ToVec5(Q(n))) << "q(N) is the constant qf (eq. 20)";
  for (int j = -1; j <= n; ++j) Eigen::Map<Vec5<double>>(Q(j)) = variables.q[j + 1];
  for (int j = 0; j < n; ++j) Eigen::Map<Vec5<double>>(U(j)) = variables.u[j];
  duration_ = variables.duration_s;
}

void GaitProblem::Build() {
  const int n = options_.num_intervals;
  const StateBounds& sb = options_.state_bounds;
  const TorqueBounds& tb = options_.torque_bounds;
  blocks_ = std::make_unique<Blocks>();
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(problem_options);
  ceres::Problem& p = *problem_;
  double* T = &duration_;

  // Variables and their boxes (eq. 19, 22, 23).
  for (int j = -1; j <= n; ++j) p.AddParameterBlock(Q(j), kNumJoints);
  if (options_.q_box_as_bounds) {
    for (int j = 1; j < n; ++j) {  // q(-1) is a ghost, not a state: no box
      for (int i = 0; i < kNumJoints; ++i) {
        p.SetParameterLowerBound(Q(j), i, sb.q_min(i));
        p.SetParameterUpperBound(Q(j), i, sb.q_max(i));
      }
    }
  } else {
    for (int j = 1; j < n; ++j) {
      blocks_->limit_penalty.push_back(
          std::make_unique<JointLimitResidual::PenaltyType>(ConstraintKind::kInequality));
      auto* limit = JointLimitResidual::Create(sb.q_min, sb.q_max,
                                               blocks_->limit_penalty.back().get());
      blocks_->limit.push_back(&limit->functor());
      p.AddResidualBlock(limit, nullptr, Q(j));
    }
  }
  // eq. 20, q(N) = qf, and with it the position half of eq. 21,
  // q(0) = R q(N) = R qf, hold exactly: both nodes are constants.  (The
  // periodicity residual still measures q(0) - R q(N); it is zero.)  A free
  // q(0) held only by a penalty drifts onto the knee bound in the early stages,
  // where Ceres' projected steps then crawl.
  Eigen::Map<Vec5<double>>(Q(n)) = options_.qf;
  Eigen::Map<Vec5<double>>(Q(0)) = BipedModel::Relabel(options_.qf);
  p.SetParameterBlockConstant(Q(n));
  p.SetParameterBlockConstant(Q(0));

  // Torques whose box is a single value (u1 = 0 in Table 2) are held constant.
  std::vector<int> fixed_torques;
  for (int i = 0; i < kNumJoints; ++i) {
    if (tb.u_min(i) == tb.u_max(i)) fixed_torques.push_back(i);
  }
  if (!fixed_torques.empty()) {
    torque_manifold_ = std::make_unique<ceres::SubsetManifold>(kNumJoints, fixed_torques);
  }
  for (int j = 0; j < n; ++j) {
    p.AddParameterBlock(U(j), kNumJoints, torque_manifold_.get());
    for (int i = 0; i < kNumJoints; ++i) {
      if (tb.u_min(i) == tb.u_max(i)) {
        U(j)[i] = tb.u_min(i);
        continue;
      }
      p.SetParameterLowerBound(U(j), i, tb.u_min(i));
      p.SetParameterUpperBound(U(j), i, tb.u_max(i));
    }
  }
  p.AddParameterBlock(T, 1);
  p.SetParameterLowerBound(T, 0, options_.min_duration_s);
  p.SetParameterUpperBound(T, 0, options_.max_duration_s);

  // Cost, eq. 15-16, and dynamics, eq. 18, at j = 0..N-1.
  for (int j = 0; j < n; ++j) {
    const NodeWeight w(j, n, options_.epsilon, NodeWeight::Horizon::kInfinite);
    blocks_->cost_blocks.push_back(
        p.AddResidualBlock(TorqueCost::Create(w, options_.wu), nullptr, U(j), T));
    blocks_->cost_blocks.push_back(p.AddResidualBlock(
        SpeedCost::Create(&model_, n, w, options_.wv, options_.vd_mps), nullptr, Q(j - 1), Q(j),
        Q(j + 1), T));
    blocks_->cost_blocks.push_back(
        p.AddResidualBlock(FrictionCost::Create(&model_, n, w, options_.wr), nullptr, Q(j - 1),
                           Q(j), Q(j + 1), T));
    blocks_->dynamics_penalty.push_back(
        std::make_unique<DynamicsResidual::PenaltyType>(ConstraintKind::kEquality));
    auto* dynamics = DynamicsResidual::Create(&model_, n, blocks_->dynamics_penalty.back().get());
    blocks_->dynamics.push_back(&dynamics->functor());
    p.AddResidualBlock(dynamics, nullptr, Q(j - 1), Q(j), Q(j + 1), U(j), T);
  }

  // Periodicity, eq. 21.
  blocks_->periodicity_penalty =
      std::make_unique<PeriodicityResidual::PenaltyType>(ConstraintKind::kEquality);
  auto* periodicity =
      PeriodicityResidual::Create(&model_, n, blocks_->periodicity_penalty.get());
  blocks_->periodicity = &periodicity->functor();
  p.AddResidualBlock(periodicity, nullptr, Q(-1), Q(0), Q(1), Q(n - 2), Q(n - 1), Q(n), T);

  // The qd box (eq. 22) at every node: qd is derived, so it is a constraint.
  for (int j = 0; j <= n; ++j) {
    const bool last = j == n;
    blocks_->rate_penalty.push_back(
        std::make_unique<JointRateBoundResidual::PenaltyType>(ConstraintKind::kInequality));
    auto* rate = JointRateBoundResidual::Create(
        n, last ? JointRateBoundResidual::Stencil::kBackward
                : JointRateBoundResidual::Stencil::kCentral,
        sb.qd_min, sb.qd_max, blocks_->rate_penalty.back().get());
    blocks_->rate.push_back(&rate->functor());
    if (last) {
      p.AddResidualBlock(rate, nullptr, Q(n - 2), Q(n - 1), Q(n), T);
    } else {
      p.AddResidualBlock(rate, nullptr, Q(j - 1), Q(j), Q(j + 1), T);
    }
  }

  // Clearance at N/2 (eq. 24) and the swing foot above the ground elsewhere.
  for (int j = 1; j < n; ++j) {
    blocks_->height_penalty.push_back(
        std::make_unique<SwingFootHeightResidual::PenaltyType>(ConstraintKind::kInequality));
    auto* height = SwingFootHeightResidual::Create(
        &model_, MinimumFootHeight(j), blocks_->height_penalty.back().get());
    blocks_->height.push_back(&height->functor());
    p.AddResidualBlock(height, nullptr, Q(j));
  }
  SetRho(options_.initial_rho);
}

double GaitProblem::MinimumFootHeight(int j) const {
  const int n = options_.num_intervals;
  if (j == n / 2) return std::max(options_.clearance_m, options_.landing_clearance_m);
  return j > n / 2 ? options_.landing_clearance_m : 0.0;
}

void GaitProblem::SetRho(const std::array<double, kNumFamilies>& rho) {
  rho_ = rho;
  for (auto& pen : blocks_->dynamics_penalty) pen->SetRho(rho[kDynamics]);
  blocks_->periodicity_penalty->SetRho(rho[kPeriodicity]);
  for (auto& pen : blocks_->rate_penalty) pen->SetRho(rho[kJointRate]);
  for (auto& pen : blocks_->height_penalty) pen->SetRho(rho[kFootHeight]);
  for (auto& pen : blocks_->limit_penalty) pen->SetRho(rho[kJointLimit]);
}

ceres::Solver::Options GaitProblem::SolverOptions() const {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = options_.linear_solver;
  o.sparse_linear_algebra_library_type = options_.sparse_library;
  o.preconditioner_type = options_.preconditioner;
  o.num_threads = options_.num_threads;
  o.max_num_iterations = options_.max_iterations_per_stage;
  // Ceres follows every step on a problem with bounds by a projected line
  // search that evaluates the Jacobian again.  The bounds left (u, T) are not
  // active at the gait, and a step is still projected onto them; without the
  // search an iteration costs half as much.
  o.max_num_line_search_step_size_iterations = 0;
  // A stage need not be solved beyond what the next multiplier update can
  // use; the callback below ends it as soon as every constraint holds.
  o.function_tolerance = 1e-12;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-10;
  o.logging_type = options_.log_iterations ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  o.minimizer_progress_to_stdout = options_.log_iterations;
  // Elimination ordering.  Group 0 holds the torques u(j): every residual
  // block touches at most one u(j) (the cost, dynamics and friction terms of
  // node j), so no two of them share a residual, i.e. they form an
  // independent set.  The Schur solvers eliminate them first, each by a small
  // dense solve; SPARSE_NORMAL_CHOLESKY on SuiteSparse takes the groups as a
  // constraint on CHOLMOD's fill-reducing ordering (CAMD: the u(j) first),
  // kept because the unconstrained AMD measured no faster.  Group 1 holds the
  // joint angles q(j) and T, coupled along the trajectory (eq. 13-14 link
  // j-1, j, j+1; periodicity links the two ends).
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int j = 0; j < options_.num_intervals; ++j) {
    ordering->AddElementToGroup(const_cast<double*>(U(j)), 0);
  }
  for (int j = -1; j <= options_.num_intervals; ++j) {
    ordering->AddElementToGroup(const_cast<double*>(Q(j)), 1);
  }
  ordering->AddElementToGroup(const_cast<double*>(&duration_), 1);
  o.linear_solver_ordering = ordering;
  return o;
}

namespace {

// Ends a Ceres solve (successfully) as soon as the variables meet every
// tolerance: later iterations would only polish the cost in round-off.
class StopWhenFeasible : public ceres::IterationCallback {
 public:
  explicit StopWhenFeasible(const GaitProblem* problem) : problem_(problem) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0 || !summary.step_is_successful) return ceres::SOLVER_CONTINUE;
    return problem_->WithinTolerances(problem_->Violations())
               ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
               : ceres::SOLVER_CONTINUE;
  }

 private:
  const GaitProblem* problem_;
};

}  // namespace

GaitSolveResult GaitProblem::Solve(const std::function<void(const StageReport&)>& on_stage) {
  const auto start = std::chrono::steady_clock::now();
  GaitSolveResult result;
  ConstraintViolations before = Violations();
  for (int stage = 0; stage < options_.max_stages; ++stage) {
    // Fresh options (and ordering) each stage: Ceres edits the ordering it is
    // given, dropping the blocks that are constant in that solve.
    // The first stage shapes the trajectory at the guessed T; freed at once,
    // T runs to its lower bound for some speeds (measured: vd >= 0.7).
    if (options_.hold_duration_first_stage && stage <= 1) {
      if (stage == 0) {
        problem_->SetParameterBlockConstant(&duration_);
      } else {
        problem_->SetParameterBlockVariable(&duration_);
      }
    }
    ceres::Solver::Options solver_options = SolverOptions();
    StopWhenFeasible stop_when_feasible(this);
    solver_options.update_state_every_iteration = true;
    solver_options.callbacks.push_back(&stop_when_feasible);
    StageReport report;
    report.stage = stage;
    report.rho = rho_;
    ceres::Solve(solver_options, problem_.get(), &report.summary);
    if (options_.q_box_as_bounds) report.held_at_bounds = UpdateActiveSet();
    report.violations = Violations();
    report.cost_j1 = CostJ1();
    result.total_iterations += static_cast<int>(report.summary.iterations.size()) - 1;
    result.stages.push_back(report);
    if (on_stage) on_stage(report);
    if (!report.summary.IsSolutionUsable()) break;
    if (WithinTolerances(report.violations)) {
      result.converged = true;
      break;
    }
    UpdatePenalties(report.violations, before);
    before = report.violations;
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

void GaitProblem::UpdatePenalties(const ConstraintViolations& now,
                                  const ConstraintViolations& before) {
  const int n = options_.num_intervals;
  double c[2 * kNumJoints];
  const double* T = &duration_;
  for (int j = 0; j < n; ++j) {
    blocks_->dynamics[j]->Constraint(Q(j - 1), Q(j), Q(j + 1), U(j), T, c);
    blocks_->dynamics_penalty[j]->UpdateMultipliers(c);
  }
  blocks_->periodicity->Constraint(Q(-1), Q(0), Q(1), Q(n - 2), Q(n - 1), Q(n), T, c);
  blocks_->periodicity_penalty->UpdateMultipliers(c);
  for (int j = 0; j <= n; ++j) {
    if (j == n) {
      blocks_->rate[j]->Constraint(Q(n - 2), Q(n - 1), Q(n), T, c);
    } else {
      blocks_->rate[j]->Constraint(Q(j - 1), Q(j), Q(j + 1), T, c);
    }
    blocks_->rate_penalty[j]->UpdateMultipliers(c);
  }
  for (int j = 1; j < n; ++j) {
    blocks_->height[j - 1]->Constraint(Q(j), c);
    blocks_->height_penalty[j - 1]->UpdateMultipliers(c);
  }
  for (size_t k = 0; k < blocks_->limit.size(); ++k) {
    blocks_->limit[k]->Constraint(Q(static_cast<int>(k) + 1), c);
    blocks_->limit_penalty[k]->UpdateMultipliers(c);
  }
  // Raise the weight of a family whose violation is above its tolerance and
  // did not fall enough.
  const std::array<double, kNumFamilies> tolerance = {
      options_.dynamics_tolerance_nm, options_.periodicity_tolerance,
      options_.inequality_tolerance, options_.inequality_tolerance,
      options_.inequality_tolerance};
  std::array<double, kNumFamilies> rho = rho_;
  for (int f = 0; f < kNumFamilies; ++f) {
    if (now.OfFamily(f) > tolerance[f] &&
        now.OfFamily(f) > options_.stall_ratio * before.OfFamily(f)) {
      rho[f] = std::min(rho[f] * options_.rho_growth, options_.max_rho);
    }
  }
  SetRho(rho);
}

void GaitProblem::ApplyManifold(int j) {
  const unsigned mask = held_[j + 1];
  if (mask == (1u << kNumJoints) - 1) {
    problem_->SetManifold(Q(j), nullptr);
    problem_->SetParameterBlockConstant(Q(j));
    return;
  }
  if (problem_->IsParameterBlockConstant(Q(j))) problem_->SetParameterBlockVariable(Q(j));
  if (mask == 0) {
    problem_->SetManifold(Q(j), nullptr);
    return;
  }
  if (!hold_manifolds_[mask]) {
    std::vector<int> held;
    for (int i = 0; i < kNumJoints; ++i) {
      if (mask & (1u << i)) held.push_back(i);
    }
    hold_manifolds_[mask] = std::make_unique<ceres::SubsetManifold>(kNumJoints, held);
  }
  problem_->SetManifold(Q(j), hold_manifolds_[mask].get());
}

int GaitProblem::UpdateActiveSet() {
  const int n = options_.num_intervals;
  const StateBounds& sb = options_.state_bounds;
  // The gradient of the whole (penalized) cost in the joint angles of the
  // free nodes 1..N-1, with nothing held.
  std::vector<double*> blocks;
  for (int j = 1; j < n; ++j) {
    held_[j + 1] = 0u;
    ApplyManifold(j);
    blocks.push_back(Q(j));
  }
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.parameter_blocks = blocks;
  std::vector<double> gradient;
  CHECK(problem_->Evaluate(evaluate, nullptr, nullptr, &gradient, nullptr));
  int count = 0;
  for (int j = 1; j < n; ++j) {
    for (int i = 0; i < kNumJoints; ++i) {
      const double g = gradient[(j - 1) * kNumJoints + i];
      // Descent (-g) would leave the box through the bound it sits on.
      const bool out_low = Q(j)[i] <= sb.q_min(i) && g > 0.0;
      const bool out_high = Q(j)[i] >= sb.q_max(i) && g < 0.0;
      if (out_low || out_high) {
        held_[j + 1] |= 1u << i;
        ++count;
      }
    }
    ApplyManifold(j);
  }
  return count;
}

ConstraintViolations GaitProblem::Violations() const {
  const int n = options_.num_intervals;
  const double* T = &duration_;
  ConstraintViolations v;
  double c[2 * kNumJoints];
  for (int j = 0; j < n; ++j) {
    blocks_->dynamics[j]->Constraint(Q(j - 1), Q(j), Q(j + 1), U(j), T, c);
    v.dynamics_nm = std::max(
        v.dynamics_nm, Penalty<kNumJoints>::Violation(ConstraintKind::kEquality, c));
  }
  blocks_->periodicity->Constraint(Q(-1), Q(0), Q(1), Q(n - 2), Q(n - 1), Q(n), T, c);
  v.periodicity = Penalty<2 * kNumJoints>::Violation(ConstraintKind::kEquality, c);
  for (int j = 0; j <= n; ++j) {
    if (j == n) {
      blocks_->rate[j]->Constraint(Q(n - 2), Q(n - 1), Q(n), T, c);
    } else {
      blocks_->rate[j]->Constraint(Q(j - 1), Q(j), Q(j + 1), T, c);
    }
    v.joint_rate_radps = std::max(
        v.joint_rate_radps, Penalty<2 * kNumJoints>::Violation(ConstraintKind::kInequality, c));
  }
  for (int j = 1; j < n; ++j) {
    const double height = model_.Position(Point::kSwingFoot, Vec5<double>(ToVec5(Q(j))))(1);
    if (j == n / 2) v.clearance_m = std::max(0.0, options_.clearance_m - height);
    v.foot_below_ground_m = std::max(v.foot_below_ground_m, MinimumFootHeight(j) - height);
  }
  v.final_posture = (ToVec5(Q(n)) - options_.qf).cwiseAbs().maxCoeff();
  const StateBounds& sb = options_.state_bounds;
  const TorqueBounds& tb = options_.torque_bounds;
  for (int j = 0; j <= n; ++j) {
    const Vec5<double> q = ToVec5(Q(j));
    v.q_box = std::max({v.q_box, (sb.q_min - q).maxCoeff(), (q - sb.q_max).maxCoeff()});
  }
  for (int j = 0; j < n; ++j) {
    const Vec5<double> u = ToVec5(U(j));
    v.u_box = std::max({v.u_box, (tb.u_min - u).maxCoeff(), (u - tb.u_max).maxCoeff()});
  }
  return v;
}

bool GaitProblem::WithinTolerances(const ConstraintViolations& v) const {
  return v.dynamics_nm <= options_.dynamics_tolerance_nm &&
         v.periodicity <= options_.periodicity_tolerance &&
         v.final_posture <= options_.periodicity_tolerance &&
         v.Inequalities() <= options_.inequality_tolerance;
}

double GaitProblem::CostJ1() const {
  // Each cost block's value is r^T r / 2; J1 = sum r^T r (eq. 15).
  double j1 = 0.0;
  for (const ceres::ResidualBlockId id : blocks_->cost_blocks) {
    double cost = 0.0;
    CHECK(problem_->EvaluateResidualBlock(id, /*apply_loss_function=*/false, &cost, nullptr,
                                          nullptr));
    j1 += 2.0 * cost;
  }
  return j1;
}

PhysicalValidity GaitProblem::Validity() const {
  const int n = options_.num_intervals;
  const double dt = duration_ / n;
  const Vec2<double> no_force(0.0, 0.0);
  PhysicalValidity v;
  v.min_normal_force_n = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    const Vec5<double> q = ToVec5(Q(j));
    const Vec5<double> qd = CentralVelocity(Q(j - 1), Q(j + 1), dt);
    const Vec5<double> qdd = model_.ForwardDynamics(q, qd, Vec5<double>(ToVec5(U(j))), no_force);
    const Vec2<double> f = model_.GroundReaction(q, qd, qdd, no_force);
    v.min_normal_force_n = std::min(v.min_normal_force_n, f(1));
    v.max_friction_ratio = std::max(v.max_friction_ratio, std::abs(f(0)) / f(1));
  }
  const ImpactResult<double> impact =
      model_.Impact(Vec5<double>(ToVec5(Q(n))), BackwardVelocity(Q(n - 2), Q(n - 1), Q(n), dt));
  v.impact_impulse_ns = impact.impulse;
  v.impact_friction_ratio = std::abs(impact.impulse(0)) / impact.impulse(1);
  v.old_stance_foot_velocity_mps = impact.old_stance_foot_velocity;
  return v;
}

Gait GaitProblem::ToGait() const {
  const int n = options_.num_intervals;
  const double dt = duration_ / n;
  Gait gait;
  gait.T = duration_;
  gait.N = n;
  gait.vd = options_.vd_mps;
  gait.cost = CostJ1();
  for (int j = 0; j <= n; ++j) {
    GaitNode node;
    node.t = j * dt;
    node.q = ToVec5(Q(j));
    if (j < n) {
      CentralDerivatives(Q(j - 1), Q(j), Q(j + 1), dt, &node.qd, &node.qdd);
      node.u = ToVec5(U(j));
    } else {
      // Row N: the backward differences of the trajectory (docs/conventions.md);
      // u(N) repeats u(0), the gait being periodic.
      node.qd = BackwardVelocity(Q(n - 2), Q(n - 1), Q(n), dt);
      node.qdd = (ToVec5(Q(n)) - 2.0 * ToVec5(Q(n - 1)) + ToVec5(Q(n - 2))) / (dt * dt);
      node.u = ToVec5(U(0));
    }
    gait.nodes.push_back(node);
  }
  return gait;
}

std::string FormatStage(const StageReport& s) {
  char line[512];
  std::snprintf(line, sizeof(line),
                "stage %2d  rho (dyn, per, rate, height, limit) = (%.0e, %.0e, %.0e, %.0e, %.0e)  "
                "iterations %3d  held %2d  J1 %.10f  |dyn| %.2e N*m  |per| %.2e  ineq %.2e",
                s.stage, s.rho[kDynamics], s.rho[kPeriodicity], s.rho[kJointRate],
                s.rho[kFootHeight], s.rho[kJointLimit],
                static_cast<int>(s.summary.iterations.size()) - 1, s.held_at_bounds, s.cost_j1,
                s.violations.dynamics_nm, s.violations.periodicity,
                s.violations.Inequalities());
  return line;
}

}  // namespace biped
