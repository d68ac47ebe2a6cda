// The joint-rate box of eq. 22 (|qd_i| <= 5 rad/s in Table 2) at one node:
//
//   qd_min <= v = qd(j) <= qd_max,
//
// qd(j) by eq. 13 at j = 0..N-1 (kCentral: q(j-1), q(j+1)), or by the
// backward difference at j = N (kBackward: q(N-2), q(N-1), q(N)).  qd is
// derived from q, so the box cannot be a parameter bound.
//
// Parameters: three consecutive nodes q(a), q(a+1), q(a+2) [5 each], T [1]
// (kCentral uses the outer two).  Values: 5 (rad/s).
#ifndef BIPED_RESIDUALS_JOINT_RATE_CONSTRAINT_H_
#define BIPED_RESIDUALS_JOINT_RATE_CONSTRAINT_H_

#include <array>
#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class JointRateConstraint : public JointBox {
 public:
  static constexpr ConstraintKind kKind = ConstraintKind::kBox;
  static constexpr int kNumResiduals = kNumJoints;
  using ParameterSizes = std::integer_sequence<int, 5, 5, 5, 1>;
  enum class Stencil { kCentral, kBackward };

  JointRateConstraint(int num_intervals, Stencil stencil, const Vec5<double>& qd_min,
                      const Vec5<double>& qd_max)
      : JointBox(qd_min, qd_max), num_intervals_(num_intervals), stencil_(stencil) {}

  template <typename T>
  bool operator()(const T* q_a, const T* q_b, const T* q_c, const T* duration, T* rate) const {
    const T dt = duration[0] / double(num_intervals_);
    const Vec5<T> qd = stencil_ == Stencil::kCentral ? CentralVelocity(q_a, q_c, dt)
                                                     : BackwardVelocity(q_a, q_b, q_c, dt);
    for (int i = 0; i < kNumJoints; ++i) rate[i] = qd(i);
    return true;
  }

 private:
  int num_intervals_;
  Stencil stencil_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_JOINT_RATE_CONSTRAINT_H_
