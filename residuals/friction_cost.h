// Friction term of the Lagrangian (eq. 16) at node j, weighted as in eq. 15/30:
//
//   r = sqrt(wr w_j(T)) f1h(q(j), qd(j), qdd(j)),
//
// the horizontal ground reaction at the stance foot by the inverse dynamics
// of the robot, as the paper computes it: with qd(j), qdd(j) of eq. 13-14,
//   f1 = sum_k m_k pddot_k + m_tot g (0, 1)     (BipedModel::GroundReaction).
// On the feasible set of eq. 18, qdd(j) = M^-1 (u(j) - h), so this equals
// f1h(x(j), u(j)) of the forward dynamics and the constrained optimum is the
// same; it needs no 5x5 solve and does not depend on u(j).
//
// Parameters: q(j-1) [5], q(j) [5], q(j+1) [5], T [1].  Residuals: 1.
#ifndef BIPED_RESIDUALS_FRICTION_COST_H_
#define BIPED_RESIDUALS_FRICTION_COST_H_

#include <cmath>

#include "biped/model.h"
#include <utility>

#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class FrictionCost {
 public:
  static constexpr int kNumResiduals = 1;
  using ParameterSizes = std::integer_sequence<int, 5, 5, 5, 1>;

  FrictionCost(const BipedModel* model, int num_intervals, const NodeWeight& weight, double wr)
      : model_(model), num_intervals_(num_intervals), weight_(weight), wr_(wr) {}

  template <typename T>
  bool operator()(const T* q_prev, const T* q, const T* q_next, const T* duration,
                  T* residual) const {
    residual[0] = SqrtWeight(wr_, weight_, duration[0]) *
                  NodeGroundReaction(*model_, num_intervals_, q_prev, q, q_next, duration[0])(0);
    return true;
  }

  static ceres::CostFunction* Create(const BipedModel* model, int num_intervals,
                                     const NodeWeight& weight, double wr) {
    return CreateAutoDiff(new FrictionCost(model, num_intervals, weight, wr));
  }

 private:
  const BipedModel* model_;
  int num_intervals_;
  NodeWeight weight_;
  double wr_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_FRICTION_COST_H_
