// Friction term of the Lagrangian (eq. 16) at node j, weighted as in eq. 15/30:
//
//   r = sqrt(wr w_j(T)) f1h(x(j), u(j)),
//
// the horizontal ground reaction at the stance foot under the motion the
// torques produce (the paper's "inverse dynamics of the robot"):
//   qdd = M^-1 (u - h),   f1 = sum_k m_k pddot_k + m_tot g (0, 1)
// (BipedModel::GroundReaction), with qd(j) by eq. 13.
//
// Parameters: q(j-1) [5], q(j) [5], q(j+1) [5], u(j) [5], T [1].  Residuals: 1.
#ifndef BIPED_RESIDUALS_FRICTION_COST_H_
#define BIPED_RESIDUALS_FRICTION_COST_H_

#include <cmath>

#include "biped/model.h"
#include "ceres/autodiff_cost_function.h"
#include "residuals/discretization.h"

namespace biped {

class FrictionCost {
 public:
  FrictionCost(const BipedModel* model, int num_intervals, const NodeWeight& weight, double wr)
      : model_(model), num_intervals_(num_intervals), weight_(weight), wr_(wr) {}

  template <typename T>
  bool operator()(const T* q_prev, const T* q, const T* q_next, const T* u, const T* duration,
                  T* residual) const {
    using std::sqrt;
    const T dt = duration[0] / double(num_intervals_);
    const Vec5<T> qd = CentralVelocity(q_prev, q_next, dt);
    const Vec5<T> qv = ToVec5(q);
    const Vec2<T> no_force(T(0.0), T(0.0));
    const Vec5<T> qdd = model_->ForwardDynamics(qv, qd, ToVec5(u), no_force);
    residual[0] = sqrt(wr_ * weight_(duration[0])) *
                  model_->GroundReaction(qv, qd, qdd, no_force)(0);
    return true;
  }

  static ceres::CostFunction* Create(const BipedModel* model, int num_intervals,
                                     const NodeWeight& weight, double wr) {
    return new ceres::AutoDiffCostFunction<FrictionCost, 1, 5, 5, 5, 5, 1>(
        new FrictionCost(model, num_intervals, weight, wr));
  }

 private:
  const BipedModel* model_;
  int num_intervals_;
  NodeWeight weight_;
  double wr_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_FRICTION_COST_H_
