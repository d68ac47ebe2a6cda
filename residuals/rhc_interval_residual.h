// The receding horizon problem of eq. 30-32 with h = 1, in its two free
// blocks q(1) and u(0), built from the gait optimizer's own functors on the
// one-interval stencil (q(-1), q(0) = q(t), q(1)) with T = Tc and N = 1
// (RhcGhostNode of discretization.h: q(-1) = q(1) - 2 Tc qd(t)):
//
//   r = [ Penalized<DynamicsConstraint>    eq. 18 (5)
//         TorqueCost                       eq. 16 torque term, finite horizon (5)
//         SpeedCost                        eq. 16 speed term (1; a constant: qd(0) is fixed)
//         FrictionCost                     eq. 16 friction term (1)
//         Penalized<JointRateConstraint>   eq. 22 at node 1, backward stencil (10)
//         Penalized<BoxConstraint>         eq. 22, q(1) in Table 2's box (10) ]
//
// The backward stencil at node 1 is the velocity the endpoint cost of eq. 28
// uses (EndpointCost).
//
// Parameters: q(1) [5], u(0) [5].  Residuals: 32.  The state x(t) is read
// from RhcConstants, which the controller updates before every solve.
#ifndef BIPED_RESIDUALS_RHC_INTERVAL_RESIDUAL_H_
#define BIPED_RESIDUALS_RHC_INTERVAL_RESIDUAL_H_

#include <utility>

#include "biped/model.h"
#include "residuals/box_constraint.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"
#include "residuals/dynamics_constraint.h"
#include "residuals/friction_cost.h"
#include "residuals/joint_rate_constraint.h"
#include "residuals/penalty.h"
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
  using ParameterSizes = std::integer_sequence<int, 5, 5>;

  // The functors hold their own weights and penalties (set by the caller).
  RhcIntervalResidual(double horizon_s, const RhcConstants* constants,
                      const Penalized<DynamicsConstraint>& dynamics, const TorqueCost& torque,
                      const SpeedCost& speed, const FrictionCost& friction,
                      const Penalized<JointRateConstraint>& rate,
                      const Penalized<BoxConstraint>& limit)
      : horizon_s_(horizon_s), constants_(constants), dynamics_(dynamics), torque_(torque),
        speed_(speed), friction_(friction), rate_(rate), limit_(limit) {}

  template <typename T>
  bool operator()(const T* q1, const T* u0, T* residual) const {
    const T tc(horizon_s_);
    T q0[kNumJoints], ghost[kNumJoints];
    for (int i = 0; i < kNumJoints; ++i) q0[i] = T(constants_->q0[i]);
    RhcGhostNode(q1, constants_->qd0, horizon_s_, ghost);
    const T* q0_const = q0;
    const T* ghost_const = ghost;
    const T* tc_const = &tc;
    T* r = residual;
    dynamics_(ghost_const, q0_const, q1, u0, tc_const, r);
    torque_(u0, tc_const, r + 5);
    speed_(ghost_const, q0_const, q1, tc_const, r + 10);
    friction_(ghost_const, q0_const, q1, tc_const, r + 11);
    rate_(ghost_const, q0_const, q1, tc_const, r + 12);
    limit_(q1, r + 22);
    return true;
  }

  static ceres::CostFunction* Create(const RhcIntervalResidual& functor) {
    return CreateAutoDiff(new RhcIntervalResidual(functor));
  }

 private:
  double horizon_s_;
  const RhcConstants* constants_;
  Penalized<DynamicsConstraint> dynamics_;
  TorqueCost torque_;
  SpeedCost speed_;
  FrictionCost friction_;
  Penalized<JointRateConstraint> rate_;
  Penalized<BoxConstraint> limit_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_RHC_INTERVAL_RESIDUAL_H_
