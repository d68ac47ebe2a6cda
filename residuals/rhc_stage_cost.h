// The receding horizon controller's running cost in the state x = (q, qd)
// and the torque u, for its cost-to-go (include/biped/cost_to_go.h): eq. 16's
// terms as RhcIntervalResidual has them (TorqueCost, SpeedCost, FrictionCost
// at node 0 of a one-interval grid of length h, weight eps^0 h) at the step
// of RhcStepModel,
//
//   r = sqrt(h) (sqrt(wu) u,  sqrt(wv) (v(x) - vd),  sqrt(wr) f1h(x, qdd(x, u))),
//
// r^T r = L h, and Ceres' cost 1/2 r^T r is the RHC problem's running cost.
// Parameters: x [10], u [5].  Residuals: 7.
#ifndef BIPED_RESIDUALS_RHC_STAGE_COST_H_
#define BIPED_RESIDUALS_RHC_STAGE_COST_H_

#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"
#include "residuals/rhc_step_model.h"
#include "residuals/torque_cost.h"

namespace biped {

class RhcStageCost {
 public:
  static constexpr int kNumResiduals = 5 + 1 + 1;
  using ParameterSizes = std::integer_sequence<int, kStateSize, kNumJoints>;

  // eq. 16's weights and vd; epsilon enters only through eps^0 = 1.
  RhcStageCost(const BipedModel* model, double step_s, double epsilon, double wu, double wv,
               double wr, double vd)
      : model_(model), step_s_(step_s),
        weight_(0, 1, epsilon, NodeWeight::Horizon::kFinite), torque_(weight_, wu), wv_(wv),
        wr_(wr), vd_(vd) {}

  // The stencil of the step gives SpeedCost and FrictionCost exactly qd(0) =
  // qd and qdd(0) = qdd (eq. 13-14 on q(-1), q(0), q(1)); they are evaluated
  // here from qd and qdd directly, without the stencil's differences, whose
  // cancellation (q(1) - 2 q(0) + q(-1) ~ h^2 qdd) costs digits.
  template <typename T>
  bool operator()(const T* x, const T* u, T* residual) const {
    const Vec5<T> q = ToVec5(x), qd = ToVec5(x + kNumJoints);
    const Vec5<T> qdd = RhcStepAcceleration(*model_, x, u);
    const T h(step_s_);
    torque_(u, &h, residual);
    const T v = model_->Velocity(Point::kHip, q, qd)(0);
    residual[5] = SqrtWeight(wv_, weight_, h) * (v - vd_);
    residual[6] = SqrtWeight(wr_, weight_, h) *
                  model_->GroundReaction(q, qd, qdd, Vec2<T>(T(0.0), T(0.0)))(0);
    return true;
  }

  static ceres::CostFunction* Create(const RhcStageCost& functor) {
    return CreateAutoDiff(new RhcStageCost(functor));
  }

 private:
  const BipedModel* model_;
  double step_s_;
  NodeWeight weight_;
  TorqueCost torque_;
  double wv_, wr_, vd_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_RHC_STAGE_COST_H_
