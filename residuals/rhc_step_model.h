// The receding horizon controller's one-step model in the state x = (q, qd)
// and the torque u, for its cost-to-go (include/biped/cost_to_go.h): the
// one-interval stencil of RhcIntervalResidual with the dynamics (eq. 18)
// solved, over a step of length h,
//
//   qdd   = M(q)^-1 (u - h(q, qd))
//   x'    = (q + h qd + h^2/2 qdd,  qd + h qdd)
//
// (q(1) and RhcEndVelocity of the stencil: a constant-acceleration step).
// Parameters: x [10], u [5].  Residuals: 10 (x', not a residual to drive to
// zero: the map whose Jacobian the cost-to-go's recursion needs).
#ifndef BIPED_RESIDUALS_RHC_STEP_MODEL_H_
#define BIPED_RESIDUALS_RHC_STEP_MODEL_H_

#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

constexpr int kStateSize = 2 * kNumJoints;

// qdd = M(q)^-1 (u - h(q, qd)) at the state x = (q, qd).
template <typename T>
Vec5<T> RhcStepAcceleration(const BipedModel& model, const T* x, const T* u) {
  const Vec5<T> q = ToVec5(x), qd = ToVec5(x + kNumJoints), tau = ToVec5(u);
  return model.ForwardDynamics(q, qd, tau, Vec2<T>(T(0.0), T(0.0)));
}

class RhcStepModel {
 public:
  static constexpr int kNumResiduals = kStateSize;
  using ParameterSizes = std::integer_sequence<int, kStateSize, kNumJoints>;

  RhcStepModel(const BipedModel* model, double step_s) : model_(model), step_s_(step_s) {}

  template <typename T>
  bool operator()(const T* x, const T* u, T* x_next) const {
    const Vec5<T> qdd = RhcStepAcceleration(*model_, x, u);
    for (int i = 0; i < kNumJoints; ++i) {
      x_next[i] = x[i] + step_s_ * x[kNumJoints + i] + 0.5 * step_s_ * step_s_ * qdd(i);
      x_next[kNumJoints + i] = x[kNumJoints + i] + step_s_ * qdd(i);
    }
    return true;
  }

  static ceres::CostFunction* Create(const BipedModel* model, double step_s) {
    return CreateAutoDiff(new RhcStepModel(model, step_s));
  }

 private:
  const BipedModel* model_;
  double step_s_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_RHC_STEP_MODEL_H_
