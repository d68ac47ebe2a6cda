// The swing foot above the ground between two nodes, on the interpolant the
// gait file defines (InterpolateGait, docs/conventions.md: cubic Hermite of
// q between q(j), qd(j) and q(j+1), qd(j+1)), at kNumResiduals sample times
// of interval [j, j+1]:
//
//   v_k = p2v(q(t_k)) - h(t_k) >= 0,   t_k = (j + s_k) T / N,
//   s_k = (k + 1/2) / kNumResiduals,   k = 0..kNumResiduals-1,
//
//   h(t) = min(h_land, v_land (T - t))   in the landing half (t > T / 2),
//   h(t) = 0                             before it.
//
// h is a statement in continuous time: the foot stays h_land above the
// ground through the landing half until the last h_land / v_land seconds,
// where the least height falls linearly to 0 at t = T.  It means the same at
// every N (README, "The experiments' gait"); the samples get denser with N.
// The samples sit strictly inside the interval (the nodes are
// SwingFootHeightConstraint's), so whether t_k > T / 2 depends only on j
// (N is even).
//
// qd(j) is eq. 13, and qd(N) the backward difference, as the gait file's
// rows: kInterior (interval j in 0..N-2) reads q(j-1), q(j), q(j+1), q(j+2);
// kLast (interval N-1) reads q(N-3), q(N-2), q(N-1), q(N), of which q(N-3)
// is unused.
//
// Parameters: q(a), q(a+1), q(a+2), q(a+3) [5 each], T [1].  Values: 4 (m).
#ifndef BIPED_RESIDUALS_INTERPOLATED_FOOT_HEIGHT_CONSTRAINT_H_
#define BIPED_RESIDUALS_INTERPOLATED_FOOT_HEIGHT_CONSTRAINT_H_

#include <array>
#include <utility>

#include "biped/model.h"
#include "glog/logging.h"
#include "residuals/chain_rule.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

// The least swing-foot height h(t) above (the landing profile).
struct LandingProfile {
  double height_m = 0.0;    // h_land
  double slope_mps = 0.0;   // v_land; > 0 if height_m > 0
  template <typename T>
  T At(const T& time_to_go) const {
    if (height_m == 0.0) return T(0.0);
    const T ramp = slope_mps * time_to_go;
    return ramp < T(height_m) ? ramp : T(height_m);
  }
};

class InterpolatedFootHeightConstraint : public AtLeast<4> {
 public:
  static constexpr ConstraintKind kKind = ConstraintKind::kLowerBound;
  static constexpr int kNumResiduals = 4;
  using ParameterSizes = std::integer_sequence<int, 5, 5, 5, 5, 1>;
  enum class Stencil { kInterior, kLast };

  // Interval j in [0, N), landing: whether it lies in the landing half
  // (j >= N/2).
  InterpolatedFootHeightConstraint(const BipedModel* model, int num_intervals, int interval,
                                   const LandingProfile& profile)
      : AtLeast(0.0), model_(model), num_intervals_(num_intervals), interval_(interval),
        stencil_(interval == num_intervals - 1 ? Stencil::kLast : Stencil::kInterior),
        landing_(2 * interval >= num_intervals), profile_(profile) {
    CHECK_GE(num_intervals, 4);
    CHECK(interval >= 0 && interval < num_intervals);
  }

  // The nodes the parameters start at: q(a), a = j - 1 (kInterior), N - 3
  // (kLast).
  int first_node() const { return stencil_ == Stencil::kLast ? num_intervals_ - 3 : interval_ - 1; }

  template <typename T>
  bool operator()(const T* q_a, const T* q_b, const T* q_c, const T* q_d, const T* duration,
                  T* values) const {
    // The Hermite tangents dt qd(j), dt qd(j+1): eq. 13 and the backward
    // difference times dt, free of T (the posture between the nodes does not
    // depend on the step's duration, only the profile does).
    const T* q0;  // q(j)
    const T* q1;  // q(j+1)
    Vec5<T> m0, m1;
    for (int i = 0; i < kNumJoints; ++i) {
      if (stencil_ == Stencil::kInterior) {
        m0(i) = 0.5 * (q_c[i] - q_a[i]);
        m1(i) = 0.5 * (q_d[i] - q_b[i]);
      } else {
        m0(i) = 0.5 * (q_d[i] - q_b[i]);
        m1(i) = 0.5 * (3.0 * q_d[i] - 4.0 * q_c[i] + q_b[i]);
      }
    }
    if (stencil_ == Stencil::kInterior) {
      q0 = q_b;
      q1 = q_c;
    } else {
      q0 = q_c;
      q1 = q_d;
    }
    for (int k = 0; k < kNumResiduals; ++k) {
      const double s = (k + 0.5) / kNumResiduals;
      const double s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
                   h11 = s3 - s2;
      Vec5<T> q;
      for (int i = 0; i < kNumJoints; ++i) {
        q(i) = h00 * q0[i] + h10 * m0(i) + h01 * q1[i] + h11 * m1(i);
      }
      // The height by the chain rule through the interpolated posture
      // (chain_rule.h): the model's work over its 5 entries, not over the 21
      // parameters.
      const T height = ComposeScalar<kNumJoints>(
          [this](const auto& posture) { return model_->Position(Point::kSwingFoot, posture)(1); },
          q);
      T least(0.0);
      if (landing_) {
        const double remaining = 1.0 - (interval_ + s) / num_intervals_;  // (T - t) / T
        least = profile_.At(T(remaining) * duration[0]);
      }
      values[k] = height - least;
    }
    return true;
  }

 private:
  const BipedModel* model_;
  int num_intervals_;
  int interval_;
  Stencil stencil_;
  bool landing_;
  LandingProfile profile_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_INTERPOLATED_FOOT_HEIGHT_CONSTRAINT_H_
