// The swing foot above a least height at one node:
//
//   v = p2v(q(j)) >= h_min,
//
// p2v the swing foot's height (Fig. 1).  h_min = 0.05 m at j = N/2 is the
// foot clearance of eq. 24; h_min = 0 at the other interior nodes keeps the
// foot out of the ground (docs/conventions.md: eq. 24 alone lets the optimum
// put the foot through the ground).
//
// Parameters: q(j) [5].  Values: 1 (m).
#ifndef BIPED_RESIDUALS_SWING_FOOT_HEIGHT_CONSTRAINT_H_
#define BIPED_RESIDUALS_SWING_FOOT_HEIGHT_CONSTRAINT_H_

#include <array>
#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class SwingFootHeightConstraint : public AtLeast<1> {
 public:
  static constexpr ConstraintKind kKind = ConstraintKind::kLowerBound;
  static constexpr int kNumResiduals = 1;
  using ParameterSizes = std::integer_sequence<int, 5>;

  SwingFootHeightConstraint(const BipedModel* model, double min_height_m)
      : AtLeast(min_height_m), model_(model) {}

  template <typename T>
  bool operator()(const T* q, T* height) const {
    height[0] = model_->Position(Point::kSwingFoot, ToVec5(q))(1);
    return true;
  }

 private:
  const BipedModel* model_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_SWING_FOOT_HEIGHT_CONSTRAINT_H_
