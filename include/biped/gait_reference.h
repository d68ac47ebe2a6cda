// The reference the receding horizon controller tracks (§3.2): the gait
// state xo(t') nearest the current state by the hip's horizontal position
// relative to the stance ankle, and the gait's state a horizon later.
//
// On the gait, p_hip,x(q(t)) grows monotonically through the step (the stance
// leg vaults forward), so t' is found by bisection on a table of p_hip,x
// sampled along the interpolated gait; a hip behind the gait's first posture
// maps to t' = 0, one ahead of its last to t' = T.
//
// States between nodes come from InterpolateGait (cubic Hermite).  Past the
// end of the step (t' + Tc > T, while the robot has not yet struck the
// ground) the reference continues the pre-impact motion, q = qf + (t - T)
// qd(N), qd = qd(N), for at most one horizon.  Not wrapped through the impact
// map: that state is in the next step's labels, which the robot has not
// reached.  Not clamped at qf: a reference standing still at qf would brake
// the swing leg before it reaches the ground.
#ifndef BIPED_GAIT_REFERENCE_H_
#define BIPED_GAIT_REFERENCE_H_

#include <vector>

#include "biped/gait.h"
#include "biped/model.h"

namespace biped {

class GaitReference {
 public:
  GaitReference(const BipedModel& model, const Gait& gait, int samples_per_interval = 20);

  // t' in [0, T] whose gait posture has the hip at hip_x_rel (m, from the
  // stance ankle).
  double NearestTime(double hip_x_rel) const;
  // The gait's state at t in [0, T + one horizon] (see above).
  GaitState StateAt(double t) const;
  // True if p_hip,x grows along the whole gait (NearestTime's assumption).
  bool monotonic() const { return monotonic_; }

 private:
  Gait gait_;
  std::vector<double> t_;      // sample times
  std::vector<double> hip_x_;  // p_hip,x at those times
  bool monotonic_ = true;
};

}  // namespace biped

#endif  // BIPED_GAIT_REFERENCE_H_
