#include "biped/rhc_controller.h"

#include <algorithm>
#include <cmath>

#include "glog/logging.h"
#include "residuals/endpoint_cost.h"

namespace biped {

std::string RhcOptions::Validate() const {
  if (!(horizon_s > 0.0)) return "the horizon Tc must be > 0";
  if (!(endpoint_scale > 0.0)) return "the endpoint scale must be > 0";
  for (double w : endpoint_weights) {
    if (!(w >= 0.0)) return "endpoint weights must be >= 0";
  }
  if (!(epsilon > 0.0 && epsilon < 1.0)) return "epsilon must be in (0, 1)";
  if (!(dynamics_rho > 0.0) || !(bounds_rho > 0.0) || !(torque_rho > 0.0)) {
    return "penalty weights must be > 0";
  }
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (!(function_tolerance > 0.0)) return "function_tolerance must be > 0";
  return "";
}

RhcController::RhcController(const BipedModel& model, const Gait& gait,
                             const RhcOptions& options)
    : model_(model), options_(options), reference_(model, gait) {
  const std::string invalid = options_.Validate();
  CHECK(invalid.empty()) << invalid;
  const TorqueBounds& authority = options_.torque_bounds;
  const double max_torque = authority.u_max.cwiseAbs().maxCoeff();
  for (int i = 0; i < 2 * kNumJoints; ++i) {
    const int joint = i % kNumJoints;
    const double scale = options_.scale_by_torque_authority
                             ? std::abs(authority.u_max(joint)) / max_torque
                             : 1.0;
    sf_[i] = options_.endpoint_scale * scale * options_.endpoint_weights[i];
  }
  const double tc = options_.horizon_s;
  const NodeWeight weight(0, 1, options_.epsilon, NodeWeight::Horizon::kFinite);
  dynamics_penalty_ = std::make_unique<DynamicsResidual::PenaltyType>(
      ConstraintKind::kEquality, options_.dynamics_rho);
  rate_penalty_ = std::make_unique<JointRateBoundResidual::PenaltyType>(
      ConstraintKind::kInequality, options_.bounds_rho);
  limit_penalty_ = std::make_unique<JointLimitResidual::PenaltyType>(
      ConstraintKind::kInequality, options_.bounds_rho);
  const StateBounds& sb = options_.state_bounds;
  const RhcIntervalResidual interval(
      tc, &constants_, DynamicsResidual(&model_, 1, dynamics_penalty_.get()),
      TorqueCost(weight, options_.wu), SpeedCost(&model_, 1, weight, options_.wv, options_.vd_mps),
      FrictionCost(&model_, 1, weight, options_.wr),
      JointRateBoundResidual(1, JointRateBoundResidual::Stencil::kBackward, sb.qd_min, sb.qd_max,
                             rate_penalty_.get()),
      JointLimitResidual(sb.q_min, sb.q_max, limit_penalty_.get()));

  q1_.fill(0.0);
  u0_.fill(0.0);
  last_qdd_.fill(0.0);
  problem_ = std::make_unique<ceres::Problem>();
  problem_->AddResidualBlock(RhcIntervalResidual::Create(interval), nullptr, q1_.data(),
                             u0_.data());
  problem_->AddResidualBlock(EndpointCost::Create(sf_.data(), tc, &constants_), nullptr,
                             q1_.data());
  const TorqueBounds& tb = options_.torque_bounds;
  if (options_.torque_bounds_as_penalty) {
    torque_penalty_ = std::make_unique<JointLimitResidual::PenaltyType>(
        ConstraintKind::kInequality, options_.torque_rho);
    problem_->AddResidualBlock(
        JointLimitResidual::Create(tb.u_min, tb.u_max, torque_penalty_.get()), nullptr,
        u0_.data());
  } else {
    for (int i = 0; i < kNumJoints; ++i) {
      problem_->SetParameterLowerBound(u0_.data(), i, tb.u_min(i));
      problem_->SetParameterUpperBound(u0_.data(), i, tb.u_max(i));
    }
  }

  // A 10-variable problem: dense QR, one thread, silent.
  solver_options_.linear_solver_type = ceres::DENSE_QR;
  solver_options_.num_threads = 1;
  // The problem is linear in q(1) and u(0) but for the one-sided penalties:
  // start and stay at Gauss-Newton steps.  From Ceres' default radius (1e4)
  // the badly scaled directions (the dynamics penalty against the torque
  // cost) stay damped for ~25 iterations, and a bound met on the way (|u1|
  // <= 50) stalls the solve there (measured).
  solver_options_.initial_trust_region_radius = 1e16;
  solver_options_.max_num_iterations = options_.max_iterations;
  solver_options_.logging_type = ceres::SILENT;
  solver_options_.use_nonmonotonic_steps = options_.use_nonmonotonic_steps;
  solver_options_.function_tolerance = options_.function_tolerance;
  solver_options_.parameter_tolerance = 1e-14;
  solver_options_.gradient_tolerance = 1e-14;
}

RhcController::~RhcController() = default;

Vec5<double> RhcController::Compute(const ControllerInput& in) {
  // The reference: t' by the hip's position from the stance ankle, and the
  // gait a horizon later.
  const double hip_x = model_.Position(Point::kHip, in.q)(0);
  const double t_ref = reference_.NearestTime(hip_x) + options_.horizon_s;
  const GaitState ref = reference_.StateAt(t_ref);
  for (int i = 0; i < kNumJoints; ++i) {
    constants_.q0[i] = in.q(i);
    constants_.qd0[i] = in.qd(i);
    constants_.reference[i] = ref.q(i);
    constants_.reference[kNumJoints + i] = ref.qd(i);
  }
  // Warm start from the last solution: its acceleration and torque, from the
  // new state, q(1) = q + Tc qd + Tc^2 qdd / 2 (the stencil's prediction).
  const TorqueBounds& tb = options_.torque_bounds;
  const double tc = options_.horizon_s;
  for (int i = 0; i < kNumJoints; ++i) {
    q1_[i] = in.q(i) + tc * in.qd(i) + 0.5 * tc * tc * last_qdd_[i];
    u0_[i] = std::clamp(u0_[i], tb.u_min(i), tb.u_max(i));
  }
  ceres::Solve(solver_options_, problem_.get(), &summary_);
  ++solves_;
  max_iterations_used_ = std::max(max_iterations_used_,
                                  static_cast<int>(summary_.iterations.size()) - 1);
  if (!summary_.IsSolutionUsable()) ++failed_solves_;
  if (summary_.termination_type == ceres::NO_CONVERGENCE) ++iteration_limit_hits_;

  Vec5<double> u(u0_.data());
  if (torque_penalty_) {
    // The torque box's multipliers, one update per step as the dynamics';
    // the actuator saturates at the box.
    double c[JointLimitResidual::kNumResiduals];
    JointLimitResidual(tb.u_min, tb.u_max, torque_penalty_.get()).Constraint(u0_.data(), c);
    torque_penalty_->UpdateMultipliers(c);
    max_torque_violation_ = std::max(
        max_torque_violation_,
        JointLimitResidual::PenaltyType::Violation(ConstraintKind::kInequality, c));
    u = u.cwiseMax(tb.u_min).cwiseMin(tb.u_max);
  }
  for (int i = 0; i < kNumJoints; ++i) {
    last_qdd_[i] = 2.0 * (q1_[i] - in.q(i) - tc * in.qd(i)) / (tc * tc);
  }
  // The dynamics defect of eq. 18 at the solution.
  double ghost[kNumJoints], defect[kNumJoints];
  for (int i = 0; i < kNumJoints; ++i) {
    ghost[i] = q1_[i] - 2.0 * options_.horizon_s * in.qd(i);
  }
  DynamicsResidual(&model_, 1, dynamics_penalty_.get())
      .Constraint(ghost, constants_.q0, q1_.data(), u0_.data(), &options_.horizon_s, defect);
  last_defect_ = Vec5<double>(defect).cwiseAbs().maxCoeff();
  // The method of multipliers, one update per control step: consecutive
  // problems differ little, so the shift lambda / rho converges as the robot
  // walks and the defect vanishes without a large rho (which would leave the
  // torque to round-off: see RhcOptions::dynamics_rho).
  dynamics_penalty_->UpdateMultipliers(defect);
  max_defect_ = std::max(max_defect_, last_defect_);
  return u;
}

void RhcController::WriteSummaryFields(JsonWriter* json) const {
  json->Key("rhc_max_dynamics_defect_nm").Value(max_defect_);
  json->Key("rhc_solves").Value(solves_);
  json->Key("rhc_max_iterations").Value(max_iterations_used_);
  json->Key("rhc_failed_solves").Value(failed_solves_);
  json->Key("rhc_iteration_limit_hits").Value(iteration_limit_hits_);
  json->Key("rhc_torque_bounds").Value(options_.torque_bounds_as_penalty ? "penalty" : "ceres");
  json->Key("rhc_max_torque_bound_violation_nm").Value(max_torque_violation_);
  json->Key("rhc_endpoint_scale").Value(options_.endpoint_scale);
  json->Key("rhc_scale_by_torque_authority").Value(options_.scale_by_torque_authority);
  json->Key("rhc_sf").BeginArray();
  for (double w : sf_) json->Value(w);
  json->EndArray();
  json->Key("rhc_horizon_s").Value(options_.horizon_s);
}

}  // namespace biped
