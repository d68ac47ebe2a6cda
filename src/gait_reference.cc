#include "biped/gait_reference.h"

#include <algorithm>

#include "glog/logging.h"

namespace biped {

GaitReference::GaitReference(const BipedModel& model, const Gait& gait,
                             int samples_per_interval)
    : gait_(gait) {
  CHECK_GE(samples_per_interval, 1);
  const int samples = gait.N * samples_per_interval;
  for (int k = 0; k <= samples; ++k) {
    const double t = gait.T * k / samples;
    t_.push_back(t);
    hip_x_.push_back(model.Position(Point::kHip, InterpolateGait(gait, t).q)(0));
    if (k > 0 && hip_x_[k] <= hip_x_[k - 1]) monotonic_ = false;
  }
}

double GaitReference::NearestTime(double hip_x_rel) const {
  if (hip_x_rel <= hip_x_.front()) return 0.0;
  if (hip_x_rel >= hip_x_.back()) return gait_.T;
  // First sample at or beyond hip_x_rel, then linear between the two.
  const size_t k = std::lower_bound(hip_x_.begin(), hip_x_.end(), hip_x_rel) - hip_x_.begin();
  const double s = (hip_x_rel - hip_x_[k - 1]) / (hip_x_[k] - hip_x_[k - 1]);
  return t_[k - 1] + s * (t_[k] - t_[k - 1]);
}

GaitState GaitReference::StateAt(double t) const {
  if (t <= gait_.T) return InterpolateGait(gait_, t);
  const GaitNode& end = gait_.nodes.back();
  GaitState s;
  s.q = end.q + (t - gait_.T) * end.qd;
  s.qd = end.qd;
  s.u = end.u;
  return s;
}

}  // namespace biped
