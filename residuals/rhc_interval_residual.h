// The receding horizon problem of eq. 30-32 with h = 1, in its two free
// blocks q(1) and u(0), built from the gait optimizer's own functors.
//
// x(0) = x(t) is fixed (eq. 32).  On the one-interval grid (dt = Tc) eq. 13
// at j = 0 needs q(-1); qd(0) = x(t)'s rate fixes it:
//
//   q(-1) = q(1) - 2 Tc qd(t).
//
// On the stencil (q(-1), q(0) = q(t), q(1)) and u(0), with T = Tc and N = 1:
//
//   r = [ DynamicsResidual        eq. 18, penalty (5)
//         TorqueCost              eq. 16 torque term, finite horizon (5)
//         SpeedCost               eq. 16 speed term (1; a constant: qd(0) is fixed)
//         FrictionCost            eq. 16 friction term (1)
//         JointRateBoundResidual  eq. 22 at node 1, backward stencil (10)
//         JointLimitResidual      eq. 22, q(1) in Table 2's box (10) ]
//
// The backward stencil at node 1, (3 q(1) - 4 q(0) + q(-1)) / (2 Tc), is
// qd(1) = 2 (q(1) - q(t)) / Tc - qd(t): the velocity the endpoint cost of
// eq. 28 uses (EndpointCost).
//
// Parameters: q(1) [5], u(0) [5].  Residuals: 32.  The state x(t) is read
// from RhcConstants, which the controller updates before every solve.
#ifndef BIPED_RESIDUALS_RHC_INTERVAL_RESIDUAL_H_
#define BIPED_RESIDUALS_RHC_INTERVAL_RESIDUAL_H_

#include "biped/model.h"
#include "ceres/autodiff_cost_function.h"
#include "residuals/discretization.h"
#include "residuals/dynamics_residual.h"
#include "residuals/friction_cost.h"
#include "residuals/joint_limit_residual.h"
#include "residuals/joint_rate_bound_residual.h"
#include "residuals/speed_cost.h"
#include "residuals/torque_cost.h"

namespace biped {

// What changes between control steps: the current state and the reference.
struct RhcConstants {
  double q0[kNumJoints] = {};
  double qd0[kNumJoints] = {};
  double reference[2 * kNumJoints] = {};  // xo(t' + Tc) = (q, qd)
};

class RhcIntervalResidual {
 public:
  static constexpr int kNumResiduals = 5 + 5 + 1 + 1 + 10 + 10;

  // The functors hold their own weights and penalties (set by the caller).
  RhcIntervalResidual(double horizon_s, const RhcConstants* constants,
                      const DynamicsResidual& dynamics, const TorqueCost& torque,
                      const SpeedCost& speed, const FrictionCost& friction,
                      const JointRateBoundResidual& rate, const JointLimitResidual& limit)
      : horizon_s_(horizon_s), constants_(constants), dynamics_(dynamics), torque_(torque),
        speed_(speed), friction_(friction), rate_(rate), limit_(limit) {}

  template <typename T>
  bool operator()(const T* q1, const T* u0, T* residual) const {
    const T tc(horizon_s_);
    T q0[kNumJoints], ghost[kNumJoints];
    for (int i = 0; i < kNumJoints; ++i) {
      q0[i] = T(constants_->q0[i]);
      ghost[i] = q1[i] - 2.0 * horizon_s_ * constants_->qd0[i];
    }
    T* r = residual;
    dynamics_(ghost, q0, q1, u0, &tc, r);
    torque_(u0, &tc, r + 5);
    speed_(ghost, q0, q1, &tc, r + 10);
    friction_(ghost, q0, q1, &tc, r + 11);
    rate_(ghost, q0, q1, &tc, r + 12);
    limit_(q1, r + 22);
    return true;
  }

  static ceres::CostFunction* Create(const RhcIntervalResidual& functor) {
    return new ceres::AutoDiffCostFunction<RhcIntervalResidual, kNumResiduals, 5, 5>(
        new RhcIntervalResidual(functor));
  }

 private:
  double horizon_s_;
  const RhcConstants* constants_;
  DynamicsResidual dynamics_;
  TorqueCost torque_;
  SpeedCost speed_;
  FrictionCost friction_;
  JointRateBoundResidual rate_;
  JointLimitResidual limit_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_RHC_INTERVAL_RESIDUAL_H_
