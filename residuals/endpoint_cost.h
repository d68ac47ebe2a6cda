// Endpoint cost of the receding horizon problem (eq. 28-29):
//
//   phi = dx^T Sf dx,   dx = x(h) - xo(t' + Tc),   r = sqrt(Sf) dx,
//
// Sf diagonal.  With h = 1, x(1) = (q(1), qd(1)) and qd(1) the backward
// difference of the trajectory (docs/conventions.md's rule for a last node),
// RhcEndVelocity of discretization.h.  The reference and the current state
// are read from RhcConstants.
//
// Parameters: q(1) [5].  Residuals: 10 (q, then qd).
#ifndef BIPED_RESIDUALS_ENDPOINT_COST_H_
#define BIPED_RESIDUALS_ENDPOINT_COST_H_

#include <cmath>

#include "biped/model.h"
#include <utility>

#include "residuals/constraint.h"
#include "residuals/discretization.h"
#include "residuals/rhc_interval_residual.h"

namespace biped {

class EndpointCost {
 public:
  static constexpr int kNumResiduals = 2 * kNumJoints;
  using ParameterSizes = std::integer_sequence<int, 5>;

  // sf: the diagonal of Sf (10 entries, >= 0).
  EndpointCost(const double* sf, double horizon_s, const RhcConstants* constants)
      : horizon_s_(horizon_s), constants_(constants) {
    for (int i = 0; i < kNumResiduals; ++i) sqrt_sf_[i] = std::sqrt(sf[i]);
  }

  template <typename T>
  bool operator()(const T* q1, T* residual) const {
    for (int i = 0; i < kNumJoints; ++i) {
      const T qd1 = RhcEndVelocity(q1[i], constants_->q0[i], constants_->qd0[i], horizon_s_);
      residual[i] = sqrt_sf_[i] * (q1[i] - constants_->reference[i]);
      residual[kNumJoints + i] =
          sqrt_sf_[kNumJoints + i] * (qd1 - constants_->reference[kNumJoints + i]);
    }
    return true;
  }

  static ceres::CostFunction* Create(const double* sf, double horizon_s,
                                     const RhcConstants* constants) {
    return CreateAutoDiff(new EndpointCost(sf, horizon_s, constants));
  }

 private:
  double sqrt_sf_[kNumResiduals];
  double horizon_s_;
  const RhcConstants* constants_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_ENDPOINT_COST_H_
