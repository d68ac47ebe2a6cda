// The impact map of eq. 4 with the relabelling, on the state, for the
// receding horizon controller's cost-to-go (include/biped/cost_to_go.h):
//
//   x+ = (R q-, qd+(q-, qd-))          (BipedModel::Impact)
//
// (the saltation of the event is added by the caller).  qd+ does not depend
// on q1 (a rotation of the whole robot: the foot's no-slip, no-rebound
// condition and the free impulse turn with it), so it is evaluated at q1 = 0,
// which makes that column of the Jacobian exactly zero instead of round-off.
// Parameters: x- [10].  Residuals: 10 (x+).
#ifndef BIPED_RESIDUALS_RHC_IMPACT_MAP_H_
#define BIPED_RESIDUALS_RHC_IMPACT_MAP_H_

#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"
#include "residuals/rhc_step_model.h"

namespace biped {

class RhcImpactMap {
 public:
  static constexpr int kNumResiduals = kStateSize;
  using ParameterSizes = std::integer_sequence<int, kStateSize>;

  explicit RhcImpactMap(const BipedModel* model) : model_(model) {}

  template <typename T>
  bool operator()(const T* x_minus, T* x_plus) const {
    Vec5<T> q = ToVec5(x_minus);
    q(0) = T(0.0);
    const ImpactResult<T> impact = model_->Impact(q, ToVec5(x_minus + kNumJoints));
    const Vec5<T> q_plus = BipedModel::Relabel(ToVec5(x_minus));
    for (int i = 0; i < kNumJoints; ++i) {
      x_plus[i] = q_plus(i);
      x_plus[kNumJoints + i] = impact.qd_plus(i);
    }
    return true;
  }

  static ceres::CostFunction* Create(const BipedModel* model) {
    return CreateAutoDiff(new RhcImpactMap(model));
  }

 private:
  const BipedModel* model_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_RHC_IMPACT_MAP_H_
