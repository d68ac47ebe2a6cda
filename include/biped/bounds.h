// The boxes of Table 2, read as docs/conventions.md reads them: bounds on the
// relative coordinates q, +-5 rad/s on every qd_i, and the torque limits.
#ifndef BIPED_BOUNDS_H_
#define BIPED_BOUNDS_H_

#include "biped/model.h"

namespace biped {

struct StateBounds {
  // x_min / x_max of Table 2 (eq. 25).  The knees never bend backwards:
  // q2 in [-0.8, 0] (stance knee), q5 in [0, 0.8] (swing knee).
  Vec5<double> q_min = (Vec5<double>() << -0.8, -0.8, -0.8, -0.8, 0.0).finished();
  Vec5<double> q_max = (Vec5<double>() << 0.8, 0.0, 0.8, 0.8, 0.8).finished();
  Vec5<double> qd_min = Vec5<double>::Constant(-5.0);
  Vec5<double> qd_max = Vec5<double>::Constant(5.0);

  bool Contains(const Vec5<double>& q, const Vec5<double>& qd) const {
    return (q.array() >= q_min.array()).all() && (q.array() <= q_max.array()).all() &&
           (qd.array() >= qd_min.array()).all() && (qd.array() <= qd_max.array()).all();
  }
};

// u_min / u_max (eq. 26).  The gait has no ankle torque (u1 = 0); the
// controllers may use |u1| <= 50 N*m (§4).
struct TorqueBounds {
  Vec5<double> u_min;
  Vec5<double> u_max;
  static TorqueBounds Gait() {
    TorqueBounds b;
    b.u_max << 0.0, 500.0, 500.0, 500.0, 500.0;
    b.u_min = -b.u_max;
    return b;
  }
  static TorqueBounds Control() {
    TorqueBounds b = Gait();
    b.u_max(0) = 50.0;
    b.u_min(0) = -50.0;
    return b;
  }
};

}  // namespace biped

#endif  // BIPED_BOUNDS_H_
