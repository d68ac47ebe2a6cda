// The swing foot above a minimum height at one node, as a one-sided
// constraint:
//
//   c = h_min - p2v(q(j)) <= 0,
//
// p2v the swing foot's height (Fig. 1).  h_min = 0.05 m at j = N/2 is the
// foot clearance of eq. 24; h_min = 0 at the other interior nodes keeps the
// foot out of the ground (docs/conventions.md: eq. 24 alone lets the optimum put
// the foot through the ground).
//
// Parameters: q(j) [5].  Residuals: 1.
#ifndef BIPED_RESIDUALS_SWING_FOOT_HEIGHT_RESIDUAL_H_
#define BIPED_RESIDUALS_SWING_FOOT_HEIGHT_RESIDUAL_H_

#include "biped/model.h"
#include "ceres/autodiff_cost_function.h"
#include "residuals/discretization.h"
#include "residuals/penalty.h"

namespace biped {

class SwingFootHeightResidual {
 public:
  static constexpr int kNumResiduals = 1;
  using PenaltyType = Penalty<kNumResiduals>;

  SwingFootHeightResidual(const BipedModel* model, double min_height_m,
                          const PenaltyType* penalty)
      : model_(model), min_height_m_(min_height_m), penalty_(penalty) {}

  template <typename T>
  void Constraint(const T* q, T* c) const {
    c[0] = min_height_m_ - model_->Position(Point::kSwingFoot, ToVec5(q))(1);
  }

  template <typename T>
  bool operator()(const T* q, T* residual) const {
    T c[kNumResiduals];
    Constraint(q, c);
    penalty_->Apply(c, residual);
    return true;
  }

  static ceres::AutoDiffCostFunction<SwingFootHeightResidual, kNumResiduals, 5>* Create(
      const BipedModel* model, double min_height_m, const PenaltyType* penalty) {
    return new ceres::AutoDiffCostFunction<SwingFootHeightResidual, kNumResiduals, 5>(
        new SwingFootHeightResidual(model, min_height_m, penalty));
  }

 private:
  const BipedModel* model_;
  double min_height_m_;
  const PenaltyType* penalty_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_SWING_FOOT_HEIGHT_RESIDUAL_H_
