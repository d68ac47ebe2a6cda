// The swing foot's clearance in the receding horizon problem (the gait
// problem's own: SwingFootHeightConstraint's height and the landing profile
// of InterpolatedFootHeightConstraint), at kSamples points of the interval:
//
//   v_k = p2v(q(s_k)) - h_k >= 0,   s_k = (k + 1) / kSamples,  k = 0..kSamples-1,
//   q(s) = q(t) + s Tc qd(t) + s^2 (q(1) - q(t) - Tc qd(t)),
//
// q(s) the stencil's constant-acceleration motion (q(1) at s = 1: kSamples =
// 1 is node 1 alone), h_k the least height at t' + s_k Tc, which the
// controller writes into RhcConstants before every solve: 0 in the first
// half of the step and min(h_land, v_land (T - t)) in the landing half, so
// that the bound falls to 0 at T; past T none (-inf: the foot may strike the
// ground).
//
// Parameters: q(1) [5].  Values: kSamples (m).
#ifndef BIPED_RESIDUALS_RHC_SWING_CLEARANCE_H_
#define BIPED_RESIDUALS_RHC_SWING_CLEARANCE_H_

#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/rhc_interval_residual.h"
#include "residuals/swing_foot_height_constraint.h"

namespace biped {

template <int kSamples>
class RhcSwingClearance : public AtLeast<kSamples> {
 public:
  static_assert(kSamples >= 1 && kSamples <= kMaxRhcClearanceSamples);
  static constexpr ConstraintKind kKind = ConstraintKind::kLowerBound;
  static constexpr int kNumResiduals = kSamples;
  using ParameterSizes = std::integer_sequence<int, kNumJoints>;

  RhcSwingClearance(const BipedModel* model, double horizon_s, const RhcConstants* constants)
      : AtLeast<kSamples>(0.0), height_(model, 0.0), horizon_s_(horizon_s),
        constants_(constants) {}

  // The sample's fraction of the interval.
  static double Fraction(int k) { return (k + 1.0) / kSamples; }

  template <typename T>
  bool operator()(const T* q1, T* values) const {
    for (int k = 0; k < kSamples; ++k) {
      const double s = Fraction(k);
      T q[kNumJoints];
      for (int i = 0; i < kNumJoints; ++i) {
        const double free = constants_->q0[i] + s * horizon_s_ * constants_->qd0[i];
        const double start = constants_->q0[i] + horizon_s_ * constants_->qd0[i];
        q[i] = free + s * s * (q1[i] - start);
      }
      if (!height_(q, &values[k])) return false;
      values[k] -= constants_->swing_least_height_m[k];
    }
    return true;
  }

 private:
  SwingFootHeightConstraint height_;  // its own bound unused: h_k are read per step
  double horizon_s_;
  const RhcConstants* constants_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_RHC_SWING_CLEARANCE_H_
