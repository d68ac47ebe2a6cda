// Endpoint cost of the receding horizon problem (eq. 28-29):
//
//   phi = dx^T Sf dx,   dx = x(h) - xo(t' + Tc),   r = sqrt(Sf) dx,
//
// Sf diagonal.  With h = 1, x(1) = (q(1), qd(1)) and qd(1) the backward
// difference of the trajectory (docs/conventions.md's rule for a last node):
//
//   qd(1) = (3 q(1) - 4 q(0) + q(-1)) / (2 Tc) = 2 (q(1) - q(t)) / Tc - qd(t),
//
// q(-1) = q(1) - 2 Tc qd(t) as in RhcIntervalResidual.  The reference and the
// current state are read from RhcConstants.
//
// Parameters: q(1) [5].  Residuals: 10 (q, then qd).
#ifndef BIPED_RESIDUALS_ENDPOINT_COST_H_
#define BIPED_RESIDUALS_ENDPOINT_COST_H_

#include <cmath>

#include "biped/model.h"
#include "ceres/autodiff_cost_function.h"
#include "residuals/rhc_interval_residual.h"

namespace biped {

class EndpointCost {
 public:
  static constexpr int kNumResiduals = 2 * kNumJoints;

  // sf: the diagonal of Sf (10 entries, >= 0).
  EndpointCost(const double* sf, double horizon_s, const RhcConstants* constants)
      : horizon_s_(horizon_s), constants_(constants) {
    for (int i = 0; i < kNumResiduals; ++i) sqrt_sf_[i] = std::sqrt(sf[i]);
  }

  template <typename T>
  bool operator()(const T* q1, T* residual) const {
    for (int i = 0; i < kNumJoints; ++i) {
      const T qd1 = 2.0 * (q1[i] - constants_->q0[i]) / horizon_s_ - constants_->qd0[i];
      residual[i] = sqrt_sf_[i] * (q1[i] - constants_->reference[i]);
      residual[kNumJoints + i] =
          sqrt_sf_[kNumJoints + i] * (qd1 - constants_->reference[kNumJoints + i]);
    }
    return true;
  }

  static ceres::CostFunction* Create(const double* sf, double horizon_s,
                                     const RhcConstants* constants) {
    return new ceres::AutoDiffCostFunction<EndpointCost, kNumResiduals, 5>(
        new EndpointCost(sf, horizon_s, constants));
  }

 private:
  double sqrt_sf_[kNumResiduals];
  double horizon_s_;
  const RhcConstants* constants_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_ENDPOINT_COST_H_
