// Speed term of the Lagrangian (eq. 16) at node j, weighted as in eq. 15/30:
//
//   r = sqrt(wv w_j(T)) (v(x(j)) - vd),   v = d/dt p_hip,x = J_hip,x(q(j)) qd(j),
//
// the hip's horizontal velocity, qd(j) by eq. 13.
//
// Parameters: q(j-1) [5], q(j) [5], q(j+1) [5], T [1].  Residuals: 1.
#ifndef BIPED_RESIDUALS_SPEED_COST_H_
#define BIPED_RESIDUALS_SPEED_COST_H_

#include <cmath>

#include "biped/model.h"
#include <utility>

#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class SpeedCost {
 public:
  static constexpr int kNumResiduals = 1;
  using ParameterSizes = std::integer_sequence<int, 5, 5, 5, 1>;

  SpeedCost(const BipedModel* model, int num_intervals, const NodeWeight& weight, double wv,
            double vd)
      : model_(model), num_intervals_(num_intervals), weight_(weight), wv_(wv), vd_(vd) {}

  template <typename T>
  bool operator()(const T* q_prev, const T* q, const T* q_next, const T* duration,
                  T* residual) const {
    const T dt = duration[0] / double(num_intervals_);
    const Vec5<T> qd = CentralVelocity(q_prev, q_next, dt);
    const T v = model_->Velocity(Point::kHip, ToVec5(q), qd)(0);
    residual[0] = SqrtWeight(wv_, weight_, duration[0]) * (v - vd_);
    return true;
  }

  static ceres::CostFunction* Create(const BipedModel* model, int num_intervals,
                                     const NodeWeight& weight, double wv, double vd) {
    return CreateAutoDiff(new SpeedCost(model, num_intervals, weight, wv, vd));
  }

 private:
  const BipedModel* model_;
  int num_intervals_;
  NodeWeight weight_;
  double wv_;
  double vd_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_SPEED_COST_H_
