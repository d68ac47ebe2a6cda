#include "biped/gait_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "biped/io.h"
#include "gait_transcription.h"
#include "glog/logging.h"
#include "residuals/discretization.h"

namespace biped {
namespace {

// Ranges of the options, each with its reason.
// N: eq. 21 reads q(N-2), q(N-1) besides q(-1), q(1), which coincide at
// N = 2 (Ceres rejects a block twice in one residual); above 2000 a cold
// solve takes minutes and the grid is far finer than anything it changes.
constexpr int kMinIntervals = 4;
constexpr int kMaxIntervals = 2000;
// A walking speed: above 5 m/s this model runs out of step length.
constexpr double kMaxSpeed_mps = 5.0;
// Clearances above the leg's length (0.77 m) cannot be met.
constexpr double kMaxClearance_m = 1.0;
// Swing-foot speeds: the foot of a 0.77 m leg at 5 m/s walking moves at most
// a few m/s.
constexpr double kMaxFootSpeed_mps = 10.0;
// A normal force margin above the robot's weight cannot hold through a step.
constexpr double kMaxNormalForce_n = 1000.0;
constexpr double kMaxDuration_s = 100.0;
constexpr int kMaxStages = 1000;
constexpr int kMaxIterationsPerStage = 100000;
constexpr int kMaxThreads = 256;
// The torque term is what makes the torques unique along the dynamics
// constraint's valley: below this weight the continuation stalls (measured,
// N = 50: wu = 1e-6 converges, 1e-9 and 0 end with violations of ~1e-2).
constexpr double kMinTorqueWeight = 1e-6;

// Ceres' relative cost change that ends a (tight) stage: a stage need not be
// solved beyond what the next multiplier update can use.
constexpr double kStageFunctionTolerance = 1e-12;

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

std::optional<OptionError> GaitProblemOptions::Validate() const {
  if (num_intervals < kMinIntervals || num_intervals > kMaxIntervals) {
    return OptionError{"num_intervals", "must be in [" + std::to_string(kMinIntervals) + ", " +
                                            std::to_string(kMaxIntervals) + "], got " +
                                            std::to_string(num_intervals)};
  }
  if (num_intervals % 2 != 0) {
    return OptionError{"num_intervals", "must be even (the clearance node is N/2), got " +
                                            std::to_string(num_intervals)};
  }
  if (!(vd_mps > 0.0 && vd_mps <= kMaxSpeed_mps)) {
    return OptionError{"vd_mps", "must be in (0, " + FormatShort(kMaxSpeed_mps) + "] m/s, got " +
                                     FormatShort(vd_mps)};
  }
  if (!(Finite(wu) && wu >= kMinTorqueWeight)) {
    return OptionError{"wu", "must be a finite number >= " + FormatShort(kMinTorqueWeight) +
                                 " (the torque term makes the torques unique), got " +
                                 FormatShort(wu)};
  }
  for (const auto& [field, w] : {std::pair<const char*, double>{"wv", wv}, {"wr", wr}}) {
    if (!(Finite(w) && w >= 0.0)) {
      return OptionError{field, "must be a finite number >= 0, got " + FormatShort(w)};
    }
  }
  if (!(epsilon > 0.0 && epsilon < 1.0)) {
    return OptionError{"epsilon", "must be in (0, 1), got " + FormatShort(epsilon)};
  }
  const StateBounds& sb = state_bounds;
  const TorqueBounds& tb = torque_bounds;
  for (int i = 0; i < kNumJoints; ++i) {
    for (const auto& [field, upper, lo, hi] :
         {std::tuple<std::string, std::string, double, double>{"q_min", "q_max", sb.q_min(i),
                                                               sb.q_max(i)},
          {"qd_min", "qd_max", sb.qd_min(i), sb.qd_max(i)},
          {"u_min", "u_max", tb.u_min(i), tb.u_max(i)}}) {
      const std::string joint = "(" + std::to_string(i + 1) + ")";
      if (!Finite(lo) || !Finite(hi)) {
        return OptionError{field, field + joint + " and " + upper + joint + " must be finite"};
      }
      if (!(lo <= hi)) {
        return OptionError{field, field + joint + " = " + FormatShort(lo) + " is above " +
                                      upper + joint + " = " + FormatShort(hi)};
      }
    }
  }
  if (!qf.allFinite() || !sb.Contains(qf, Vec5<double>::Zero())) {
    return OptionError{"qf", "is outside the q box"};
  }
  if (!(clearance_m >= 0.0 && clearance_m <= kMaxClearance_m)) {
    return OptionError{"clearance_m", "must be in [0, " + FormatShort(kMaxClearance_m) +
                                          "] m, got " + FormatShort(clearance_m)};
  }
  if (!(landing_height_m >= 0.0 && landing_height_m <= kMaxClearance_m)) {
    return OptionError{"landing_height_m", "must be in [0, " + FormatShort(kMaxClearance_m) +
                                               "] m, got " + FormatShort(landing_height_m)};
  }
  if (landing_height_m > 0.0 && !clearance_on_interpolant) {
    return OptionError{"landing_height_m",
                       "is a height on the interpolant: needs clearance_on_interpolant"};
  }
  if (!(landing_slope_mps >= 0.0 && landing_slope_mps <= kMaxFootSpeed_mps) ||
      (landing_height_m > 0.0 && landing_slope_mps == 0.0)) {
    return OptionError{"landing_slope_mps",
                       std::string("must be in ") + (landing_height_m > 0.0 ? "(" : "[") +
                           "0, " + FormatShort(kMaxFootSpeed_mps) + "] m/s" +
                           (landing_height_m > 0.0 ? " with a landing height" : "") +
                           ", got " + FormatShort(landing_slope_mps)};
  }
  if (!(touchdown_speed_mps >= 0.0 && touchdown_speed_mps <= kMaxFootSpeed_mps)) {
    return OptionError{"touchdown_speed_mps", "must be in [0, " +
                                                  FormatShort(kMaxFootSpeed_mps) +
                                                  "] m/s, got " + FormatShort(touchdown_speed_mps)};
  }
  if (!(min_normal_force_n >= 0.0 && min_normal_force_n <= kMaxNormalForce_n)) {
    return OptionError{"min_normal_force_n", "must be in [0, " + FormatShort(kMaxNormalForce_n) +
                                                 "] N, got " + FormatShort(min_normal_force_n)};
  }
  if (!(min_duration_s > 0.0 && min_duration_s < kMaxDuration_s)) {
    return OptionError{"min_duration_s", "must be in (0, " + FormatShort(kMaxDuration_s) +
                                             ") s, got " + FormatShort(min_duration_s)};
  }
  if (!(max_duration_s > min_duration_s && max_duration_s <= kMaxDuration_s)) {
    return OptionError{"max_duration_s", "must be above T_min = " + FormatShort(min_duration_s) +
                                             " s and at most " + FormatShort(kMaxDuration_s) +
                                             " s, got " + FormatShort(max_duration_s)};
  }
  for (const double rho : initial_rho) {
    if (!(Finite(rho) && rho > 0.0 && rho <= max_rho)) {
      return OptionError{"initial_rho", "every weight must be in (0, max_rho], got " +
                                            FormatShort(rho)};
    }
  }
  if (!(Finite(rho_growth) && rho_growth > 1.0)) {
    return OptionError{"rho_growth", "must be a finite number > 1, got " + FormatShort(rho_growth)};
  }
  if (!(stall_ratio > 0.0 && stall_ratio <= 1.0)) {
    return OptionError{"stall_ratio", "must be in (0, 1], got " + FormatShort(stall_ratio)};
  }
  if (!Finite(max_rho)) return OptionError{"max_rho", "must be finite"};
  if (max_stages < 1 || max_stages > kMaxStages) {
    return OptionError{"max_stages", "must be in [1, " + std::to_string(kMaxStages) + "], got " +
                                         std::to_string(max_stages)};
  }
  if (max_iterations_per_stage < 1 || max_iterations_per_stage > kMaxIterationsPerStage) {
    return OptionError{"max_iterations_per_stage",
                       "must be in [1, " + std::to_string(kMaxIterationsPerStage) + "], got " +
                           std::to_string(max_iterations_per_stage)};
  }
  if (loose_stages < 0 || loose_stages > kMaxStages) {
    return OptionError{"loose_stages", "must be in [0, " + std::to_string(kMaxStages) +
                                           "], got " + std::to_string(loose_stages)};
  }
  if (!(loose_function_tolerance >= kStageFunctionTolerance && loose_function_tolerance < 1.0)) {
    return OptionError{"loose_function_tolerance",
                       "must be in [" + FormatShort(kStageFunctionTolerance) + ", 1), got " +
                           FormatShort(loose_function_tolerance)};
  }
  for (const auto& [field, tolerance] :
       {std::pair<const char*, double>{"dynamics_tolerance_nm", dynamics_tolerance_nm},
        {"periodicity_tolerance", periodicity_tolerance},
        {"inequality_tolerance", inequality_tolerance}}) {
    if (!(Finite(tolerance) && tolerance > 0.0)) {
      return OptionError{field, "must be a finite number > 0"};
    }
  }
  if (num_threads < 1 || num_threads > kMaxThreads) {
    return OptionError{"num_threads", "must be in [1, " + std::to_string(kMaxThreads) + "], got " +
                                          std::to_string(num_threads)};
  }
  return std::nullopt;
}

std::optional<OptionError> GuessPerturbation::Validate() const {
  if (!(q_rad >= 0.0 && q_rad <= 1.0)) {
    return OptionError{"q_rad", "must be in [0, 1] rad, got " + FormatShort(q_rad)};
  }
  if (!(u_nm >= 0.0 && u_nm <= 500.0)) {
    return OptionError{"u_nm", "must be in [0, 500] N*m, got " + FormatShort(u_nm)};
  }
  if (!(t_fraction >= 0.0 && t_fraction <= 0.9)) {
    return OptionError{"t_fraction", "must be in [0, 0.9], got " + FormatShort(t_fraction)};
  }
  return std::nullopt;
}

double MinimumFootHeight(const GaitProblemOptions& o, int j) {
  return j == o.num_intervals / 2 ? o.clearance_m : 0.0;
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
  return std::max({family[kJointRate], family[kFootHeight], family[kJointLimit], u_box});
}

bool PhysicalValidity::Holds() const {
  return min_normal_force_n > 0.0 && impact_impulse_ns(1) > 0.0 &&
         old_stance_foot_velocity_mps(1) > 0.0;
}

// The transcription, and the penalty of each of its constraint blocks (the
// residual functors Ceres owns read them).
struct GaitProblem::Blocks {
  GaitTranscription transcription;
  std::vector<Penalty> penalties;  // one per transcription.constraints entry
  std::vector<std::unique_ptr<ceres::CostFunction>> penalized;  // their residual blocks
  std::vector<ceres::ResidualBlockId> cost_blocks;
};

std::vector<double*> GaitProblem::Pointers(const std::vector<GaitVariable>& variables) const {
  // Ceres takes mutable pointers also for an evaluation; nothing here writes.
  auto* self = const_cast<GaitProblem*>(this);
  std::vector<double*> pointers;
  for (const GaitVariable& v : variables) {
    switch (v.kind) {
      case GaitVariable::Kind::kJointAngles: pointers.push_back(self->Q(v.node)); break;
      case GaitVariable::Kind::kTorques: pointers.push_back(self->U(v.node)); break;
      case GaitVariable::Kind::kDuration: pointers.push_back(&self->duration_); break;
    }
  }
  return pointers;
}

GaitProblem::GaitProblem(const BipedModel& model, const GaitProblemOptions& options)
    : model_(model), options_(options) {
  const std::optional<OptionError> invalid = options_.Validate();
  CHECK(!invalid) << invalid->field << ": " << invalid->message;
  q_.resize(options_.num_intervals + 2);
  u_.resize(options_.num_intervals);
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

void GaitProblem::InitializeFromGait(const Gait& gait) { InitializeFromGait(gait, gait.T); }

void GaitProblem::InitializeFromGait(const Gait& gait, double duration_s) {
  CHECK(duration_s > 0.0) << "duration " << duration_s;
  const int n = options_.num_intervals;
  duration_ = std::clamp(duration_s, options_.min_duration_s, options_.max_duration_s);
  // q(1) is the gait at phase 1/N, so eq. 13 at j = 0 with the gait's rates
  // at equal phase (d/dt scaled by gait.T / T) puts the ghost node at
  // q(1) - 2 (gait.T / N) qd_gait(0), whatever T is (clamped or not).
  const double dt = gait.T / n;
  for (int j = 1; j < n; ++j) {
    const GaitState s = InterpolateGait(gait, j * gait.T / n);
    Eigen::Map<Vec5<double>>(Q(j)) = s.q;
    Eigen::Map<Vec5<double>>(U(j)) = s.u;
  }
  const GaitState start = InterpolateGait(gait, 0.0);
  Eigen::Map<Vec5<double>>(U(0)) = start.u;
  Eigen::Map<Vec5<double>>(Q(-1)) = ToVec5(Q(1)) - 2.0 * dt * start.qd;
  ProjectIntoBounds();
}

void GaitProblem::PerturbGuess(const GuessPerturbation& perturbation) {
  const std::optional<OptionError> invalid = perturbation.Validate();
  CHECK(!invalid) << invalid->field << ": " << invalid->message;
  std::mt19937 rng(perturbation.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int n = options_.num_intervals;
  for (int j = 1; j < n; ++j) {  // q(0) = R qf and q(N) = qf stay
    for (int i = 0; i < kNumJoints; ++i) Q(j)[i] += perturbation.q_rad * unit(rng);
  }
  for (int i = 0; i < kNumJoints; ++i) Q(-1)[i] += perturbation.q_rad * unit(rng);
  for (auto& u : u_) {
    for (int i = 0; i < kNumJoints; ++i) u[i] += perturbation.u_nm * unit(rng);
  }
  duration_ *= 1.0 + perturbation.t_fraction * unit(rng);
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
  const TorqueBounds& tb = options_.torque_bounds;
  blocks_ = std::make_unique<Blocks>();
  blocks_->transcription = TranscribeGaitProblem(model_, options_);
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(problem_options);
  ceres::Problem& p = *problem_;

  // Variables and their boxes (eq. 19, 23).
  for (int j = -1; j <= n; ++j) p.AddParameterBlock(Q(j), kNumJoints);
  // eq. 20, q(N) = qf, and with it the position half of eq. 21,
  // q(0) = R q(N) = R qf, hold exactly: both nodes are constants.  A free q(0)
  // held only by a penalty drifts onto the knee bound in the early stages.
  Eigen::Map<Vec5<double>>(Q(n)) = options_.qf;
  Eigen::Map<Vec5<double>>(Q(0)) = BipedModel::Relabel(options_.qf);
  p.SetParameterBlockConstant(Q(n));
  p.SetParameterBlockConstant(Q(0));

  // Torques whose box is a single value (u1 = 0 in Table 2) are held constant
  // by a SubsetManifold; the other entries of a box are Ceres bounds.
  std::vector<int> fixed_torques;
  for (int i = 0; i < kNumJoints; ++i) {
    if (tb.u_min(i) == tb.u_max(i)) fixed_torques.push_back(i);
  }
  if (!fixed_torques.empty()) {
    torque_manifold_ = std::make_unique<ceres::SubsetManifold>(kNumJoints, fixed_torques);
  }
  for (const VariableBounds& box : blocks_->transcription.bounds) {
    double* x = Pointers({box.variable})[0];
    const bool torques = box.variable.kind == GaitVariable::Kind::kTorques;
    p.AddParameterBlock(x, box.variable.size(), torques ? torque_manifold_.get() : nullptr);
    for (int i = 0; i < box.variable.size(); ++i) {
      if (box.lower[i] == box.upper[i]) {
        x[i] = box.lower[i];
        continue;
      }
      p.SetParameterLowerBound(x, i, box.lower[i]);
      p.SetParameterUpperBound(x, i, box.upper[i]);
    }
  }

  // The residual blocks, in the makers' order: each constraint as its
  // penalty, and the costs.
  const GaitTranscription& t = blocks_->transcription;
  blocks_->penalties.reserve(t.constraints.size());  // the functors point into it
  for (const ConstraintBlock& block : t.constraints) {
    blocks_->penalties.emplace_back(block.kind, block.num_values());
  }
  auto add_constraints = [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      blocks_->penalized.emplace_back(t.constraints[k].penalized(&blocks_->penalties[k]));
      p.AddResidualBlock(blocks_->penalized.back().get(), nullptr,
                         Pointers(t.constraints[k].variables));
    }
  };
  add_constraints(0, t.constraints_before_costs);
  for (const CostBlock& cost : t.costs) {
    blocks_->cost_blocks.push_back(
        p.AddResidualBlock(cost.cost.get(), nullptr, Pointers(cost.variables)));
  }
  add_constraints(t.constraints_before_costs, t.constraints.size());
  SetRho(options_.initial_rho);
}

void GaitProblem::SetRho(const std::array<double, kNumFamilies>& rho) {
  rho_ = rho;
  const std::vector<ConstraintBlock>& constraints = blocks_->transcription.constraints;
  for (size_t k = 0; k < constraints.size(); ++k) {
    blocks_->penalties[k].SetRho(rho[constraints[k].family]);
  }
}

GaitPenaltyState GaitProblem::PenaltyState() const {
  GaitPenaltyState state;
  state.num_intervals = options_.num_intervals;
  state.rho = rho_;
  for (const Penalty& penalty : blocks_->penalties) state.multipliers.push_back(penalty.lambda());
  return state;
}

void GaitProblem::SetPenaltyState(const GaitPenaltyState& state) {
  CHECK_EQ(state.num_intervals, options_.num_intervals) << "a state of another grid";
  CHECK_EQ(state.multipliers.size(), blocks_->penalties.size())
      << "a state of other constraint blocks";
  for (size_t k = 0; k < state.multipliers.size(); ++k) {
    blocks_->penalties[k].SetMultipliers(state.multipliers[k]);
  }
  for (const double rho : state.rho) CHECK(rho > 0.0 && std::isfinite(rho)) << "rho " << rho;
  SetRho(state.rho);
  warm_penalties_ = true;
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
  o.function_tolerance = kStageFunctionTolerance;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-10;
  o.logging_type = options_.log_iterations ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  o.minimizer_progress_to_stdout = options_.log_iterations;
  // Elimination ordering.  Group 0 holds the torques u(j): every residual
  // block touches at most one u(j) (the cost and dynamics terms of node j),
  // so no two of them share a residual, i.e. they form an independent set.
  // The Schur solvers eliminate them first, each by a small dense solve;
  // SPARSE_NORMAL_CHOLESKY on SuiteSparse takes the groups as a constraint on
  // CHOLMOD's fill-reducing ordering (CAMD: the u(j) first), kept because the
  // unconstrained AMD measured no faster.  Group 1 holds the joint angles
  // q(j) and T, coupled along the trajectory (eq. 13-14 link j-1, j, j+1;
  // periodicity links the two ends).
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

// Ends a Ceres solve at a rejected step whose candidate crossed inequality
// rows, holding them (Penalty::HoldCrossedRows).
class StopAtCrossing : public ceres::IterationCallback {
 public:
  explicit StopAtCrossing(std::vector<Penalty>* penalties) : penalties_(penalties) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0 || summary.step_is_successful) return ceres::SOLVER_CONTINUE;
    for (Penalty& penalty : *penalties_) crossed_ = penalty.HoldCrossedRows() || crossed_;
    radius_ = summary.trust_region_radius;
    return crossed_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }
  bool crossed() const { return crossed_; }
  double radius() const { return radius_; }

 private:
  std::vector<Penalty>* penalties_;
  bool crossed_ = false;
  double radius_ = 0.0;
};

// Appends a solve's iterations (without its iteration 0, the previous one's
// last) and times to *total.  Ceres' Summary starts its times and counts at
// -1 (not measured): the first part's are taken as they are, a later part's
// only where measured.
void Accumulate(const ceres::Solver::Summary& part, ceres::Solver::Summary* total) {
  const bool first = total->iterations.empty();
  total->iterations.insert(total->iterations.end(), part.iterations.begin() + (first ? 0 : 1),
                           part.iterations.end());
  auto add = [first](auto measured, auto* sum) {
    if (first) {
      *sum = measured;
    } else if (measured > 0) {
      *sum = std::max<decltype(measured)>(*sum, 0) + measured;
    }
  };
  add(part.preprocessor_time_in_seconds, &total->preprocessor_time_in_seconds);
  add(part.minimizer_time_in_seconds, &total->minimizer_time_in_seconds);
  add(part.postprocessor_time_in_seconds, &total->postprocessor_time_in_seconds);
  add(part.total_time_in_seconds, &total->total_time_in_seconds);
  add(part.linear_solver_time_in_seconds, &total->linear_solver_time_in_seconds);
  add(part.residual_evaluation_time_in_seconds, &total->residual_evaluation_time_in_seconds);
  add(part.jacobian_evaluation_time_in_seconds, &total->jacobian_evaluation_time_in_seconds);
  add(part.num_successful_steps, &total->num_successful_steps);
  add(part.num_unsuccessful_steps, &total->num_unsuccessful_steps);
  add(part.num_residual_evaluations, &total->num_residual_evaluations);
  add(part.num_jacobian_evaluations, &total->num_jacobian_evaluations);
  add(part.num_linear_solves, &total->num_linear_solves);
  total->termination_type = part.termination_type;
  total->message = part.message;
  if (first) total->initial_cost = part.initial_cost;
  total->final_cost = part.final_cost;
}

}  // namespace

void GaitProblem::SolveStage(const ceres::Solver::Options& options,
                             ceres::Solver::Summary* summary) {
  if (!options_.hold_crossed_rows) {
    ceres::Solve(options, problem_.get(), summary);
    return;
  }
  for (Penalty& penalty : blocks_->penalties) penalty.TrackCrossings(true);
  *summary = ceres::Solver::Summary();
  ceres::Solver::Options o = options;
  int left = options.max_num_iterations;
  while (left > 0) {
    StopAtCrossing stop(&blocks_->penalties);
    o.callbacks = options.callbacks;
    o.callbacks.push_back(&stop);
    o.max_num_iterations = left;
    ceres::Solver::Summary part;
    ceres::Solve(o, problem_.get(), &part);
    Accumulate(part, summary);
    left -= static_cast<int>(part.iterations.size()) - 1;
    if (!stop.crossed() || left <= 0 || !part.IsSolutionUsable()) break;
    // One step with the crossed rows held, from the radius of the rejection.
    o.callbacks = options.callbacks;
    o.max_num_iterations = 1;
    o.initial_trust_region_radius = stop.radius();
    ceres::Solver::Summary held;
    ceres::Solve(o, problem_.get(), &held);
    Accumulate(held, summary);
    left -= static_cast<int>(held.iterations.size()) - 1;
    for (Penalty& penalty : blocks_->penalties) penalty.ReleaseRows();
    if (!held.IsSolutionUsable() || held.iterations.empty()) break;
    o.initial_trust_region_radius = held.iterations.back().trust_region_radius;
  }
  for (Penalty& penalty : blocks_->penalties) penalty.TrackCrossings(false);
}

GaitSolveResult GaitProblem::Solve(const std::function<void(const StageReport&)>& on_stage) {
  const auto start = std::chrono::steady_clock::now();
  GaitSolveResult result;
  ConstraintViolations before = Violations();
  const bool warm = warm_penalties_;
  warm_penalties_ = false;
  for (int stage = 0; stage < options_.max_stages; ++stage) {
    // The first stage shapes the trajectory at the guessed T; freed at once,
    // T runs to its lower bound for some speeds (measured: vd >= 0.7).
    // A warm start (SetPenaltyState) frees T at once.
    if (stage == 0 && !warm) problem_->SetParameterBlockConstant(&duration_);
    if (stage == 1 && !warm) problem_->SetParameterBlockVariable(&duration_);
    // Fresh options (and ordering) each stage: Ceres edits the ordering it is
    // given, dropping the blocks that are constant in that solve.
    ceres::Solver::Options solver_options = SolverOptions();
    StopWhenFeasible stop_when_feasible(this);
    solver_options.update_state_every_iteration = true;
    if (stage < options_.loose_stages) {
      solver_options.function_tolerance = options_.loose_function_tolerance;
    }
    solver_options.callbacks.push_back(&stop_when_feasible);
    StageReport report;
    report.stage = stage;
    report.rho = rho_;
    SolveStage(solver_options, &report.summary);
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
  const std::vector<ConstraintBlock>& constraints = blocks_->transcription.constraints;
  for (size_t k = 0; k < constraints.size(); ++k) {
    const std::vector<double> rows = constraints[k].Rows(Pointers(constraints[k].variables).data());
    blocks_->penalties[k].UpdateMultipliers(rows.data());
  }
  // Raise the weight of a family whose violation is above its tolerance and
  // did not fall enough.
  std::array<double, kNumFamilies> rho = rho_;
  for (int f = 0; f < kNumFamilies; ++f) {
    const ConstraintFamily family = static_cast<ConstraintFamily>(f);
    if (now.family[f] > FamilyTolerance(options_, family) &&
        now.family[f] > options_.stall_ratio * before.family[f]) {
      rho[f] = std::min(rho[f] * options_.rho_growth, options_.max_rho);
    }
  }
  SetRho(rho);
}

ConstraintViolations GaitProblem::Violations() const {
  const int n = options_.num_intervals;
  ConstraintViolations v;
  for (const ConstraintBlock& block : blocks_->transcription.constraints) {
    const std::vector<double> rows = block.Rows(Pointers(block.variables).data());
    double& worst = v.family[block.family];
    worst = std::max(worst, RowViolation(block.kind, block.num_rows(), rows.data()));
  }
  const double mid_height =
      model_.Position(Point::kSwingFoot, Vec5<double>(ToVec5(Q(n / 2))))(1);
  v.clearance_m = std::max(0.0, options_.clearance_m - mid_height);
  v.final_posture = (ToVec5(Q(n)) - options_.qf).cwiseAbs().maxCoeff();
  const TorqueBounds& tb = options_.torque_bounds;
  for (int j = 0; j < n; ++j) {
    const Vec5<double> u = ToVec5(U(j));
    v.u_box = std::max({v.u_box, (tb.u_min - u).maxCoeff(), (u - tb.u_max).maxCoeff()});
  }
  return v;
}

bool GaitProblem::WithinTolerances(const ConstraintViolations& v) const {
  for (int f = 0; f < kNumFamilies; ++f) {
    if (!(v.family[f] <= FamilyTolerance(options_, static_cast<ConstraintFamily>(f)))) {
      return false;
    }
  }
  return v.final_posture <= options_.periodicity_tolerance &&
         v.u_box <= options_.inequality_tolerance;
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
                "iterations %3d  J1 %.10f  |dyn| %.2e N*m  |per| %.2e  ineq %.2e",
                s.stage, s.rho[kDynamics], s.rho[kPeriodicity], s.rho[kJointRate],
                s.rho[kFootHeight], s.rho[kJointLimit],
                static_cast<int>(s.summary.iterations.size()) - 1, s.cost_j1,
                s.violations.dynamics_nm(), s.violations.periodicity(),
                s.violations.Inequalities());
  return line;
}

}  // namespace biped
