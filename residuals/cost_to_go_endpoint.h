// Endpoint cost of the receding horizon problem as the gait's own
// cost-to-go (include/biped/cost_to_go.h), in place of eq. 28-29: with
// dx = x(1) - xo, x(1) = (q(1), RhcEndVelocity) as in EndpointCost, and the
// cost-to-go's expansion V ~ g^T dx + 1/2 dx^T P dx at xo written as
// P = R^T R, c = R^-T g,
//
//   r = sqrt(gamma) (R dx + c),     1/2 ||r||^2 = gamma (g^T dx + 1/2 dx^T P dx) + const,
//
// gamma = eps^Tc.  R, c, xo and gamma are read from CostToGoConstants, which
// the controller updates before every solve; the state x(t) from RhcConstants.
// Parameters: q(1) [5].  Residuals: 10.
#ifndef BIPED_RESIDUALS_COST_TO_GO_ENDPOINT_H_
#define BIPED_RESIDUALS_COST_TO_GO_ENDPOINT_H_

#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"
#include "residuals/rhc_interval_residual.h"
#include "residuals/rhc_step_model.h"

namespace biped {

// The endpoint's expansion, set by the controller at every step.
struct CostToGoConstants {
  double reference[kStateSize] = {};         // xo
  double r[kStateSize * kStateSize] = {};    // R, row-major
  double c[kStateSize] = {};                 // R^-T g
  double sqrt_discount = 1.0;                // sqrt(eps^Tc)
};

class CostToGoEndpoint {
 public:
  static constexpr int kNumResiduals = kStateSize;
  using ParameterSizes = std::integer_sequence<int, kNumJoints>;

  CostToGoEndpoint(double horizon_s, const RhcConstants* state,
                   const CostToGoConstants* expansion)
      : horizon_s_(horizon_s), state_(state), expansion_(expansion) {}

  template <typename T>
  bool operator()(const T* q1, T* residual) const {
    T dx[kStateSize];
    for (int i = 0; i < kNumJoints; ++i) {
      dx[i] = q1[i] - expansion_->reference[i];
      dx[kNumJoints + i] = RhcEndVelocity(q1[i], state_->q0[i], state_->qd0[i], horizon_s_) -
                           expansion_->reference[kNumJoints + i];
    }
    for (int i = 0; i < kStateSize; ++i) {
      T sum(expansion_->c[i]);
      for (int j = 0; j < kStateSize; ++j) sum += expansion_->r[i * kStateSize + j] * dx[j];
      residual[i] = expansion_->sqrt_discount * sum;
    }
    return true;
  }

  static ceres::CostFunction* Create(double horizon_s, const RhcConstants* state,
                                     const CostToGoConstants* expansion) {
    return CreateAutoDiff(new CostToGoEndpoint(horizon_s, state, expansion));
  }

 private:
  double horizon_s_;
  const RhcConstants* state_;
  const CostToGoConstants* expansion_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_COST_TO_GO_ENDPOINT_H_
