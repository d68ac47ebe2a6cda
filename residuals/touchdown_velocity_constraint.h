// A transversal touchdown: the swing foot comes down at node N at least at a
// given vertical speed,
//
//   v = -d/dt p2v = -J2v(q(N)) qd(N) >= v_td,
//
// qd(N) the backward difference (docs/conventions.md), the velocity the gait
// file's row N holds and its interpolant ends with.  With v_td > 0 the foot
// crosses the ground instead of grazing it: the impact time is a simple root
// of p2v(t), robust to small errors of the tracking.
//
// Parameters: q(N-2), q(N-1), q(N) [5 each], T [1].  Values: 1 (m/s).
#ifndef BIPED_RESIDUALS_TOUCHDOWN_VELOCITY_CONSTRAINT_H_
#define BIPED_RESIDUALS_TOUCHDOWN_VELOCITY_CONSTRAINT_H_

#include <array>
#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class TouchdownVelocityConstraint : public AtLeast<1> {
 public:
  static constexpr ConstraintKind kKind = ConstraintKind::kLowerBound;
  static constexpr int kNumResiduals = 1;
  using ParameterSizes = std::integer_sequence<int, 5, 5, 5, 1>;

  TouchdownVelocityConstraint(const BipedModel* model, int num_intervals, double min_speed_mps)
      : AtLeast(min_speed_mps), model_(model), num_intervals_(num_intervals) {}

  template <typename T>
  bool operator()(const T* q_back2, const T* q_back1, const T* q, const T* duration,
                  T* speed) const {
    const T dt = duration[0] / double(num_intervals_);
    const Vec5<T> qd = BackwardVelocity(q_back2, q_back1, q, dt);
    speed[0] = -model_->Velocity(Point::kSwingFoot, ToVec5(q), qd)(1);
    return true;
  }

 private:
  const BipedModel* model_;
  int num_intervals_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_TOUCHDOWN_VELOCITY_CONSTRAINT_H_
