// Torque term of the Lagrangian (eq. 16) at node j, weighted as in eq. 15/30:
//
//   r = sqrt(wu w_j(T)) u(j),    so that r^T r = w_j wu sum_i u_i(j)^2.
//
// Parameters: u(j) [5], T [1] (the weight depends on the duration).
// Residuals: 5.
#ifndef BIPED_RESIDUALS_TORQUE_COST_H_
#define BIPED_RESIDUALS_TORQUE_COST_H_

#include <cmath>

#include "biped/model.h"
#include <utility>

#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class TorqueCost {
 public:
  static constexpr int kNumResiduals = kNumJoints;
  using ParameterSizes = std::integer_sequence<int, 5, 1>;

  TorqueCost(const NodeWeight& weight, double wu) : weight_(weight), wu_(wu) {}

  template <typename T>
  bool operator()(const T* u, const T* duration, T* residual) const {
    const T scale = SqrtWeight(wu_, weight_, duration[0]);
    for (int i = 0; i < kNumJoints; ++i) residual[i] = scale * u[i];
    return true;
  }

  static ceres::CostFunction* Create(const NodeWeight& weight, double wu) {
    return CreateAutoDiff(new TorqueCost(weight, wu));
  }

 private:
  NodeWeight weight_;
  double wu_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_TORQUE_COST_H_
