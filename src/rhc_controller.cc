#include "biped/rhc_controller.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "biped/io.h"
#include "ceres/ceres.h"
#include "glog/logging.h"
#include "residuals/box_constraint.h"
#include "residuals/constraint.h"
#include "residuals/cost_to_go_endpoint.h"
#include "residuals/endpoint_cost.h"
#include "residuals/penalty.h"
#include "residuals/rhc_interval_residual.h"

namespace biped {
namespace {

// A control period is at most a few tens of ms; a horizon beyond 1 s is not
// one interval of eq. 30 any more.
constexpr double kMaxHorizon_s = 1.0;
constexpr int kMaxIterations = 100000;

}  // namespace

RhcOptions RhcOptions::PaperLiteral() {
  RhcOptions o;
  o.horizon_s = 0.01;
  o.endpoint_scale = 1.0;
  o.scale_by_torque_authority = false;
  return o;
}

RhcOptions RhcOptions::CostToGoSetting() {
  RhcOptions o;
  o.horizon_s = 0.01;
  o.endpoint = Endpoint::kCostToGo;
  o.cost_to_go.gait_fixed_point = true;
  return o;
}

std::optional<OptionError> RhcOptions::Validate() const {
  if (!(horizon_s > 0.0 && horizon_s <= kMaxHorizon_s)) {
    return OptionError{"horizon_s", "must be in (0, " + FormatShort(kMaxHorizon_s) +
                                        "] s, got " + FormatShort(horizon_s)};
  }
  if (!(endpoint_scale > 0.0 && std::isfinite(endpoint_scale))) {
    return OptionError{"endpoint_scale", "must be a finite number > 0"};
  }
  for (const double w : endpoint_weights) {
    if (!(w >= 0.0 && std::isfinite(w))) {
      return OptionError{"endpoint_weights", "must be finite numbers >= 0"};
    }
  }
  for (const auto& [field, w] : {std::pair<const char*, double>{"wu", wu}, {"wv", wv},
                                 {"wr", wr}}) {
    if (!(w >= 0.0 && std::isfinite(w))) {
      return OptionError{field, "must be a finite number >= 0"};
    }
  }
  if (!(epsilon > 0.0 && epsilon < 1.0)) return OptionError{"epsilon", "must be in (0, 1)"};
  if (!std::isfinite(vd_mps)) return OptionError{"vd_mps", "must be finite"};
  for (const auto& [field, rho] :
       {std::pair<const char*, double>{"dynamics_rho", dynamics_rho}, {"bounds_rho", bounds_rho},
        {"torque_rho", torque_rho}}) {
    if (!(rho > 0.0 && std::isfinite(rho))) {
      return OptionError{field, "must be a finite number > 0"};
    }
  }
  if (max_iterations < 1 || max_iterations > kMaxIterations) {
    return OptionError{"max_iterations", "must be in [1, " + std::to_string(kMaxIterations) +
                                             "], got " + std::to_string(max_iterations)};
  }
  if (!(function_tolerance > 0.0 && function_tolerance < 1.0)) {
    return OptionError{"function_tolerance", "must be in (0, 1)"};
  }
  return std::nullopt;
}

// The decision variables, what changes between steps, the penalties the
// residual functors read, and the Ceres problem over them.
struct RhcController::Problem {
  RhcConstants constants;
  CostToGoConstants cost_to_go;  // the cost-to-go endpoint's expansion
  std::array<double, kNumJoints> q1;
  std::array<double, kNumJoints> u0;
  std::array<double, kNumJoints> last_qdd;  // of the last solution (warm start)
  Penalty dynamics_penalty;
  Penalty rate_penalty;
  Penalty limit_penalty;
  Penalty torque_penalty;
  ceres::Problem problem;
  ceres::ResidualBlockId interval_block = nullptr;  // eq. 30's interval
  ceres::Solver::Options solver_options;
  ceres::Solver::Summary summary;

  explicit Problem(const RhcOptions& o)
      : dynamics_penalty(DynamicsConstraint::kKind, DynamicsConstraint::kNumResiduals,
                         o.dynamics_rho),
        rate_penalty(JointRateConstraint::kKind, JointRateConstraint::kNumResiduals,
                     o.bounds_rho),
        limit_penalty(BoxConstraint::kKind, BoxConstraint::kNumResiduals, o.bounds_rho),
        torque_penalty(BoxConstraint::kKind, BoxConstraint::kNumResiduals, o.torque_rho) {
    q1.fill(0.0);
    u0.fill(0.0);
    last_qdd.fill(0.0);
  }
};

RhcController::RhcController(const BipedModel& model, const Gait& gait,
                             const RhcOptions& options)
    : model_(model), options_(options), reference_(model, gait) {
  const std::optional<OptionError> invalid = options_.Validate();
  CHECK(!invalid) << invalid->field << ": " << invalid->message;
  const TorqueBounds& tb = options_.torque_bounds;
  const double max_torque = tb.u_max.cwiseAbs().maxCoeff();
  for (int i = 0; i < 2 * kNumJoints; ++i) {
    const int joint = i % kNumJoints;
    const double scale =
        options_.scale_by_torque_authority ? std::abs(tb.u_max(joint)) / max_torque : 1.0;
    sf_[i] = options_.endpoint_scale * scale * options_.endpoint_weights[i];
  }
  problem_ = std::make_unique<Problem>(options_);
  Problem& p = *problem_;
  const double tc = options_.horizon_s;
  AddIntervalBlock();
  if (options_.endpoint == RhcOptions::Endpoint::kCostToGo) {
    ComputeCostToGo(gait, &construction_error_);
    p.problem.AddResidualBlock(CostToGoEndpoint::Create(tc, &p.constants, &p.cost_to_go),
                               nullptr, p.q1.data());
  } else {
    p.problem.AddResidualBlock(EndpointCost::Create(sf_.data(), tc, &p.constants), nullptr,
                               p.q1.data());
  }
  // NOTE: the torque box is a penalty, not Ceres parameter bounds: with u(0)
  // on a bound, the projected steps leave the dynamics valley and crawl (the
  // solves after E1's push stalled and the robot fell; README, "Converged
  // solves").
  p.problem.AddResidualBlock(
      Penalized<BoxConstraint>::Create(BoxConstraint(tb.u_min, tb.u_max), &p.torque_penalty),
      nullptr, p.u0.data());

  // A 10-variable problem: dense QR, one thread, silent.
  ceres::Solver::Options& s = p.solver_options;
  s.linear_solver_type = ceres::DENSE_QR;
  s.num_threads = 1;
  // The problem is linear in q(1) and u(0) but for the one-sided penalties:
  // start and stay at Gauss-Newton steps.  From Ceres' default radius (1e4)
  // the badly scaled directions (the dynamics penalty against the torque
  // cost) stay damped for ~25 iterations (measured).
  s.initial_trust_region_radius = 1e16;
  s.max_num_iterations = options_.max_iterations;
  s.logging_type = ceres::SILENT;
  // Non-monotonic steps let Gauss-Newton change the active set of the
  // one-sided penalties without the trust region collapsing (the same
  // minimizer in ~70 instead of ~250 iterations after E1's push).
  s.use_nonmonotonic_steps = true;
  s.function_tolerance = options_.function_tolerance;
  s.parameter_tolerance = 1e-14;
  s.gradient_tolerance = 1e-14;
}

void RhcController::AddIntervalBlock() {
  Problem& p = *problem_;
  const NodeWeight weight(0, 1, options_.epsilon, NodeWeight::Horizon::kFinite);
  const StateBounds& sb = options_.state_bounds;
  const RhcIntervalResidual interval(
      options_.horizon_s, &p.constants,
      Penalized<DynamicsConstraint>(DynamicsConstraint(&model_, 1), &p.dynamics_penalty),
      TorqueCost(weight, options_.wu), SpeedCost(&model_, 1, weight, options_.wv, options_.vd_mps),
      FrictionCost(&model_, 1, weight, options_.wr),
      Penalized<JointRateConstraint>(
          JointRateConstraint(1, JointRateConstraint::Stencil::kBackward, sb.qd_min, sb.qd_max),
          &p.rate_penalty),
      Penalized<BoxConstraint>(BoxConstraint(sb.q_min, sb.q_max), &p.limit_penalty));
  p.interval_block = p.problem.AddResidualBlock(RhcIntervalResidual::Create(interval), nullptr,
                                                p.q1.data(), p.u0.data());
}

bool RhcController::ComputeCostToGo(const Gait& gait, std::string* why) {
  CostToGoOptions o;
  o.step_s = options_.horizon_s;
  o.wu = options_.wu;
  o.wv = options_.wv;
  o.wr = options_.wr;
  o.epsilon = options_.epsilon;
  o.vd_mps = options_.vd_mps;
  static_cast<CostToGoExpansion&>(o) = options_.cost_to_go;
  o.q_min = options_.state_bounds.q_min;
  o.q_max = options_.state_bounds.q_max;
  const auto start = std::chrono::steady_clock::now();
  auto cost_to_go = std::make_unique<CostToGo>();
  if (!CostToGo::Compute(model_, gait, o, cost_to_go.get(), why)) {
    *why = "the gait's cost-to-go cannot be computed: " + *why;
    return false;
  }
  cost_to_go_seconds_ =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  cost_to_go_ = std::move(cost_to_go);
  problem_->cost_to_go.sqrt_discount =
      o.discounted ? std::sqrt(std::pow(options_.epsilon, options_.horizon_s)) : 1.0;
  return true;
}

bool RhcController::SetReference(const Gait& gait, double vd_mps) {
  CHECK(ok()) << construction_error_;
  const double old_vd = options_.vd_mps;
  const bool new_vd = vd_mps != old_vd;
  options_.vd_mps = vd_mps;
  if (cost_to_go_ != nullptr) {
    std::string why;
    if (!ComputeCostToGo(gait, &why)) {
      // Nothing changes: the reference, vd and the expansion stay the old.
      LOG(ERROR) << why;
      options_.vd_mps = old_vd;
      return false;
    }
  }
  reference_ = GaitReference(model_, gait);
  if (new_vd) {
    // The speed term of the Lagrangian (eq. 16) holds vd by value: a new
    // interval block with the new vd (same penalties, constants and
    // variables, so the warm start and the multipliers carry over).
    problem_->problem.RemoveResidualBlock(problem_->interval_block);
    AddIntervalBlock();
  }
  return true;
}

RhcController::~RhcController() = default;

const ceres::Solver::Summary& RhcController::last_summary() const { return problem_->summary; }

Vec5<double> RhcController::last_q1() const { return Vec5<double>(problem_->q1.data()); }

Eigen::Matrix<double, 2 * kNumJoints, 1> RhcController::last_reference() const {
  return Eigen::Map<const Eigen::Matrix<double, 2 * kNumJoints, 1>>(
      problem_->constants.reference);
}

Vec5<double> RhcController::Compute(const ControllerInput& in) {
  CHECK(ok()) << construction_error_;
  Problem& p = *problem_;
  // The reference: t' by the hip's position from the stance ankle, and the
  // gait a horizon later.
  const double hip_x = model_.Position(Point::kHip, in.q)(0);
  const double t_ref = reference_.NearestTime(hip_x) + options_.horizon_s;
  const GaitState ref = reference_.StateAt(t_ref);
  for (int i = 0; i < kNumJoints; ++i) {
    p.constants.q0[i] = in.q(i);
    p.constants.qd0[i] = in.qd(i);
    p.constants.reference[i] = ref.q(i);
    p.constants.reference[kNumJoints + i] = ref.qd(i);
  }
  if (cost_to_go_ != nullptr) {
    // The expansion at the grid phase nearest t' + Tc (V is a function of the
    // state: the phase only chooses where it is expanded).
    const CostToGoNode& n = cost_to_go_->nodes()[cost_to_go_->NearestNode(t_ref)];
    Eigen::Map<Eigen::Matrix<double, kStateSize, kStateSize, Eigen::RowMajor>>(
        p.cost_to_go.r) = n.R;
    for (int i = 0; i < kStateSize; ++i) {
      p.cost_to_go.reference[i] = n.x(i);
      p.cost_to_go.c[i] = options_.cost_to_go_linear_term ? n.c(i) : 0.0;
    }
  }
  // Warm start from the last solution: its acceleration and torque, from the
  // new state, q(1) = q + Tc qd + Tc^2 qdd / 2 (the stencil's prediction).
  const TorqueBounds& tb = options_.torque_bounds;
  const double tc = options_.horizon_s;
  for (int i = 0; i < kNumJoints; ++i) {
    p.q1[i] = in.q(i) + tc * in.qd(i) + 0.5 * tc * tc * p.last_qdd[i];
    p.u0[i] = std::clamp(p.u0[i], tb.u_min(i), tb.u_max(i));
  }
  ceres::Solve(p.solver_options, &p.problem, &p.summary);
  ++solves_;
  max_iterations_used_ =
      std::max(max_iterations_used_, static_cast<int>(p.summary.iterations.size()) - 1);
  if (!p.summary.IsSolutionUsable()) ++failed_solves_;
  if (p.summary.termination_type == ceres::NO_CONVERGENCE) ++iteration_limit_hits_;

  // The torque box's multipliers, one update per step as the dynamics'; the
  // actuator saturates at the box.
  const BoxConstraint torque_box(tb.u_min, tb.u_max);
  double box_rows[NumConstraintRows(BoxConstraint::kKind, BoxConstraint::kNumResiduals)];
  ConstraintRows(BoxConstraint::kKind, BoxConstraint::kNumResiduals, p.u0.data(),
                 torque_box.lower().data(), torque_box.upper().data(), box_rows);
  p.torque_penalty.UpdateMultipliers(box_rows);
  max_torque_violation_ = std::max(
      max_torque_violation_, RowViolation(BoxConstraint::kKind, p.torque_penalty.num_rows(),
                                          box_rows));
  const Vec5<double> u = Vec5<double>(p.u0.data()).cwiseMax(tb.u_min).cwiseMin(tb.u_max);
  for (int i = 0; i < kNumJoints; ++i) {
    p.last_qdd[i] = 2.0 * (p.q1[i] - in.q(i) - tc * in.qd(i)) / (tc * tc);
  }
  // The dynamics defect of eq. 18 at the solution; the method of multipliers,
  // one update per control step: consecutive problems differ little, so the
  // shift lambda / rho converges as the robot walks and the defect vanishes
  // without a large rho (which would leave the torque to round-off).
  double ghost[kNumJoints], defect[kNumJoints];
  RhcGhostNode(p.q1.data(), p.constants.qd0, tc, ghost);
  DynamicsConstraint(&model_, 1)(ghost, p.constants.q0, p.q1.data(), p.u0.data(), &tc, defect);
  last_defect_ = Vec5<double>(defect).cwiseAbs().maxCoeff();
  p.dynamics_penalty.UpdateMultipliers(defect);  // an equality's rows are its values
  max_defect_ = std::max(max_defect_, last_defect_);
  return u;
}

void RhcController::WriteSummaryFields(JsonWriter* json) const {
  json->Key("rhc_max_dynamics_defect_nm").Value(max_defect_);
  json->Key("rhc_solves").Value(solves_);
  json->Key("rhc_max_iterations").Value(max_iterations_used_);
  json->Key("rhc_failed_solves").Value(failed_solves_);
  json->Key("rhc_iteration_limit_hits").Value(iteration_limit_hits_);
  json->Key("rhc_max_torque_bound_violation_nm").Value(max_torque_violation_);
  json->Key("rhc_endpoint_scale").Value(options_.endpoint_scale);
  json->Key("rhc_scale_by_torque_authority").Value(options_.scale_by_torque_authority);
  json->Key("rhc_sf").BeginArray();
  for (double w : sf_) json->Value(w);
  json->EndArray();
  json->Key("rhc_horizon_s").Value(options_.horizon_s);
  if (cost_to_go_ != nullptr) {
    json->Key("rhc_endpoint").Value("cost_to_go");
    json->Key("rhc_cost_to_go_discounted").Value(options_.cost_to_go.discounted);
    json->Key("rhc_cost_to_go_linear_term").Value(options_.cost_to_go_linear_term);
    json->Key("rhc_cost_to_go_final_posture_fixed")
        .Value(options_.cost_to_go.final_posture_fixed);
    json->Key("rhc_cost_to_go_ankle_torque_fixed").Value(options_.cost_to_go.ankle_torque_fixed);
    json->Key("rhc_cost_to_go_active_boxes_held").Value(options_.cost_to_go.active_boxes_held);
    json->Key("rhc_cost_to_go_held_rows").Value(cost_to_go_->held_rows());
    json->Key("rhc_cost_to_go_stage_gradient").Value(options_.cost_to_go.stage_gradient);
    json->Key("rhc_cost_to_go_gait_fixed_point").Value(options_.cost_to_go.gait_fixed_point);
    if (options_.cost_to_go.second_order) {
      json->Key("rhc_cost_to_go_second_order").Value(true);
      json->Key("rhc_cost_to_go_regularized_steps").Value(cost_to_go_->regularized_steps());
      json->Key("rhc_cost_to_go_max_regularization").Value(cost_to_go_->max_regularization());
    }
    json->Key("rhc_cost_to_go_seconds").Value(cost_to_go_seconds_);
    json->Key("rhc_cost_to_go_strides").Value(cost_to_go_->strides());
    json->Key("rhc_cost_to_go_floored_eigenvalues").Value(cost_to_go_->floored_eigenvalues());
    json->Key("rhc_cost_to_go_min_eigenvalue_ratio").Value(cost_to_go_->min_eigenvalue_ratio());
    json->Key("rhc_cost_to_go_lq_multipliers_abs").BeginArray();
    for (const std::complex<double>& m : cost_to_go_->Multipliers()) json->Value(std::abs(m));
    json->EndArray();
  }
}

}  // namespace biped
