// A box on one 5-vector block of decision variables:
//
//   lower <= v = x <= upper,
//
// the joint-angle box of eq. 22 (Table 2's x_min, x_max on q(j)) and the
// RHC's torque box |u1| <= 50, |ui| <= 500 (§4).
//
// NOTE: Ceres could impose such a box as parameter bounds, but the gait's
// optimum presses both knees against theirs, and Ceres' projected
// trust-region steps crawl along active bounds (ceres-solver issue #187;
// README, "Decisions"); as an augmented-Lagrangian penalty (Penalized<C>) the
// active bounds cost nothing special.  IPOPT takes the same block as
// variable bounds.
//
// Parameters: x [5].  Values: 5.
#ifndef BIPED_RESIDUALS_BOX_CONSTRAINT_H_
#define BIPED_RESIDUALS_BOX_CONSTRAINT_H_

#include <array>
#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"

namespace biped {

class BoxConstraint : public JointBox {
 public:
  static constexpr ConstraintKind kKind = ConstraintKind::kBox;
  static constexpr int kNumResiduals = kNumJoints;
  using ParameterSizes = std::integer_sequence<int, 5>;

  BoxConstraint(const Vec5<double>& lower, const Vec5<double>& upper) : JointBox(lower, upper) {}

  template <typename T>
  bool operator()(const T* x, T* value) const {
    for (int i = 0; i < kNumJoints; ++i) value[i] = x[i];
    return true;
  }
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_BOX_CONSTRAINT_H_
