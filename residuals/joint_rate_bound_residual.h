// The joint-rate box of eq. 22 (|qd_i| <= 5 rad/s in Table 2) at one node.
// qd is derived from q, so the box cannot be a parameter bound; it is a pair
// of one-sided constraints per joint:
//
//   c = (qd(j) - qd_max, qd_min - qd(j)) <= 0,
//
// with qd(j) by eq. 13 at j = 0..N-1 (kCentral: q(j-1), q(j+1)), or by the
// backward difference at j = N (kBackward: q(N-2), q(N-1), q(N)).
//
// Parameters: three consecutive nodes q(a), q(a+1), q(a+2) [5 each], T [1]
// (kCentral uses the outer two).  Residuals: 10.
#ifndef BIPED_RESIDUALS_JOINT_RATE_BOUND_RESIDUAL_H_
#define BIPED_RESIDUALS_JOINT_RATE_BOUND_RESIDUAL_H_

#include "biped/model.h"
#include "ceres/autodiff_cost_function.h"
#include "residuals/discretization.h"
#include "residuals/penalty.h"

namespace biped {

class JointRateBoundResidual {
 public:
  static constexpr int kNumResiduals = 2 * kNumJoints;
  using PenaltyType = Penalty<kNumResiduals>;
  enum class Stencil { kCentral, kBackward };

  JointRateBoundResidual(int num_intervals, Stencil stencil, const Vec5<double>& qd_min,
                         const Vec5<double>& qd_max, const PenaltyType* penalty)
      : num_intervals_(num_intervals), stencil_(stencil), qd_min_(qd_min), qd_max_(qd_max),
        penalty_(penalty) {}

  template <typename T>
  void Constraint(const T* q_a, const T* q_b, const T* q_c, const T* duration, T* c) const {
    const T dt = duration[0] / double(num_intervals_);
    const Vec5<T> qd = stencil_ == Stencil::kCentral ? CentralVelocity(q_a, q_c, dt)
                                                     : BackwardVelocity(q_a, q_b, q_c, dt);
    for (int i = 0; i < kNumJoints; ++i) {
      c[i] = qd(i) - qd_max_(i);
      c[kNumJoints + i] = qd_min_(i) - qd(i);
    }
  }

  template <typename T>
  bool operator()(const T* q_a, const T* q_b, const T* q_c, const T* duration,
                  T* residual) const {
    T c[kNumResiduals];
    Constraint(q_a, q_b, q_c, duration, c);
    penalty_->Apply(c, residual);
    return true;
  }

  static ceres::AutoDiffCostFunction<JointRateBoundResidual, kNumResiduals, 5, 5, 5, 1>* Create(
      int num_intervals, Stencil stencil, const Vec5<double>& qd_min, const Vec5<double>& qd_max,
      const PenaltyType* penalty) {
    return new ceres::AutoDiffCostFunction<JointRateBoundResidual, kNumResiduals, 5, 5, 5, 1>(
        new JointRateBoundResidual(num_intervals, stencil, qd_min, qd_max, penalty));
  }

 private:
  int num_intervals_;
  Stencil stencil_;
  Vec5<double> qd_min_;
  Vec5<double> qd_max_;
  const PenaltyType* penalty_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_JOINT_RATE_BOUND_RESIDUAL_H_
