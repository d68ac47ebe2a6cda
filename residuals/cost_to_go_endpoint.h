// The receding horizon problem's endpoint as the gait's own cost-to-go
// (include/biped/cost_to_go.h), and the two functors that cost-to-go is
// computed from: the RHC's one-step model and its stage cost, in the state
// x = (q, qd) and the torque u.
//
// RhcStepModel: the one-interval stencil of RhcIntervalResidual with the
// dynamics (eq. 18) solved, over a step of length h:
//
//   qdd   = M(q)^-1 (u - h(q, qd))
//   x'    = (q + h qd + h^2/2 qdd,  qd + h qdd)
//
// (q(1) and RhcEndVelocity of the stencil: a constant-acceleration step).
// Parameters: x [10], u [5].  Residuals: 10 (x', not a residual to drive to
// zero: the map whose Jacobian the cost-to-go's recursion needs).
//
// RhcStageCost: eq. 16's terms as RhcIntervalResidual has them (TorqueCost,
// SpeedCost, FrictionCost at node 0 of a one-interval grid of length h,
// weight eps^0 h) at the step of RhcStepModel: r^T r = L h, and Ceres' cost
// 1/2 r^T r is the RHC problem's running cost.
// Parameters: x [10], u [5].  Residuals: 7.
//
// RhcImpactMap: the impact map of eq. 4 with the relabelling, on the state,
// x+ = (q+, qd+) of BipedModel::Impact (the saltation of the event is added
// by the caller, include/biped/cost_to_go.h).  qd+ does not depend on q1 (a
// rotation of the whole robot: the foot's no-slip, no-rebound condition and
// the free impulse turn with it), so it is evaluated at q1 = 0, which makes
// that column of the Jacobian exactly zero instead of round-off.
// Parameters: x- [10].  Residuals: 10 (x+).
//
// CostToGoEndpoint: with dx = x(1) - xo, x(1) = (q(1), RhcEndVelocity) as in
// EndpointCost, and the cost-to-go's expansion V ~ g^T dx + 1/2 dx^T P dx at xo
// written as P = R^T R, c = R^-T g,
//
//   r = sqrt(gamma) (R dx + c),     1/2 ||r||^2 = gamma (g^T dx + 1/2 dx^T P dx) + const,
//
// gamma = eps^Tc.  R, c, xo and gamma are read from CostToGoConstants, which
// the controller updates before every solve; the state x(t) from RhcConstants.
// Parameters: q(1) [5].  Residuals: 10.
#ifndef BIPED_RESIDUALS_COST_TO_GO_ENDPOINT_H_
#define BIPED_RESIDUALS_COST_TO_GO_ENDPOINT_H_

#include <cmath>
#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"
#include "residuals/rhc_interval_residual.h"
#include "residuals/torque_cost.h"

namespace biped {

constexpr int kStateSize = 2 * kNumJoints;

// q(1) and the stencil's ghost node of the step from x with acceleration qdd.
template <typename T>
void RhcStepStencil(const T* x, const Vec5<T>& qdd, double h, T* ghost, T* q1) {
  for (int i = 0; i < kNumJoints; ++i) {
    q1[i] = x[i] + h * x[kNumJoints + i] + 0.5 * h * h * qdd(i);
    ghost[i] = q1[i] - 2.0 * h * x[kNumJoints + i];
  }
}

template <typename T>
Vec5<T> RhcStepAcceleration(const BipedModel& model, const T* x, const T* u) {
  const Vec5<T> q = ToVec5(x), qd = ToVec5(x + kNumJoints), tau = ToVec5(u);
  return model.ForwardDynamics(q, qd, tau, Vec2<T>(T(0.0), T(0.0)));
}

class RhcStepModel {
 public:
  static constexpr int kNumResiduals = kStateSize;
  using ParameterSizes = std::integer_sequence<int, kStateSize, kNumJoints>;

  RhcStepModel(const BipedModel* model, double step_s) : model_(model), step_s_(step_s) {}

  template <typename T>
  bool operator()(const T* x, const T* u, T* x_next) const {
    const Vec5<T> qdd = RhcStepAcceleration(*model_, x, u);
    for (int i = 0; i < kNumJoints; ++i) {
      x_next[i] = x[i] + step_s_ * x[kNumJoints + i] + 0.5 * step_s_ * step_s_ * qdd(i);
      x_next[kNumJoints + i] = x[kNumJoints + i] + step_s_ * qdd(i);
    }
    return true;
  }

  static ceres::CostFunction* Create(const BipedModel* model, double step_s) {
    return CreateAutoDiff(new RhcStepModel(model, step_s));
  }

 private:
  const BipedModel* model_;
  double step_s_;
};

class RhcStageCost {
 public:
  static constexpr int kNumResiduals = 5 + 1 + 1;
  using ParameterSizes = std::integer_sequence<int, kStateSize, kNumJoints>;

  // eq. 16's weights and vd; epsilon enters only through eps^0 = 1.
  RhcStageCost(const BipedModel* model, double step_s, double epsilon, double wu, double wv,
               double wr, double vd)
      : model_(model), step_s_(step_s),
        weight_(0, 1, epsilon, NodeWeight::Horizon::kFinite), torque_(weight_, wu), wv_(wv),
        wr_(wr), vd_(vd) {}

  // The stencil of the step gives SpeedCost and FrictionCost exactly qd(0) =
  // qd and qdd(0) = qdd (eq. 13-14 on q(-1), q(0), q(1)); they are evaluated
  // here from qd and qdd directly, without the stencil's differences, whose
  // cancellation (q(1) - 2 q(0) + q(-1) ~ h^2 qdd) costs digits.
  template <typename T>
  bool operator()(const T* x, const T* u, T* residual) const {
    const Vec5<T> q = ToVec5(x), qd = ToVec5(x + kNumJoints);
    const Vec5<T> qdd = RhcStepAcceleration(*model_, x, u);
    const T h(step_s_);
    torque_(u, &h, residual);
    const T v = model_->Velocity(Point::kHip, q, qd)(0);
    residual[5] = SqrtWeight(wv_, weight_, h) * (v - vd_);
    residual[6] = SqrtWeight(wr_, weight_, h) *
                  model_->GroundReaction(q, qd, qdd, Vec2<T>(T(0.0), T(0.0)))(0);
    return true;
  }

  static ceres::CostFunction* Create(const RhcStageCost& functor) {
    return CreateAutoDiff(new RhcStageCost(functor));
  }

 private:
  const BipedModel* model_;
  double step_s_;
  NodeWeight weight_;
  TorqueCost torque_;
  double wv_, wr_, vd_;
};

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
