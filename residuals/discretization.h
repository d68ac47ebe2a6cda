// The paper's midpoint discretization (eq. 12-14) on the uniform grid
// t_j = j dt, dt = T / N, and the weights of the discretized costs.
//
//   qd(j - 1/2) = (q(j) - q(j-1)) / dt                                (12)
//   qd(j)       = (qd(j - 1/2) + qd(j + 1/2)) / 2
//               = (q(j+1) - q(j-1)) / (2 dt)                          (13)
//   qdd(j)      = (qd(j + 1/2) - qd(j - 1/2)) / dt
//               = (q(j+1) - 2 q(j) + q(j-1)) / dt^2                   (14)
//
// The last node has no q(N+1); docs/conventions.md forms its velocity from the
// trajectory itself by the second-order backward difference
//
//   qd(N) = (3 q(N) - 4 q(N-1) + q(N-2)) / (2 dt).
//
// Node weights: eq. 15 (gait, infinite horizon) and eq. 30 (RHC):
//
//   w_j = eps^(j dt) dt / (1 - eps^T)    (infinite horizon, eq. 15)
//   w_j = eps^(j dt) dt                  (finite horizon, eq. 30)
#ifndef BIPED_RESIDUALS_DISCRETIZATION_H_
#define BIPED_RESIDUALS_DISCRETIZATION_H_

#include <cmath>

#include "biped/model.h"
#include "glog/logging.h"

namespace biped {

// eq. 13 and 14 at an interior node.
template <typename T>
void CentralDerivatives(const T* q_prev, const T* q, const T* q_next, const T& dt,
                        Vec5<T>* qd, Vec5<T>* qdd) {
  for (int i = 0; i < kNumJoints; ++i) {
    (*qd)(i) = (q_next[i] - q_prev[i]) / (2.0 * dt);
    (*qdd)(i) = (q_next[i] - 2.0 * q[i] + q_prev[i]) / (dt * dt);
  }
}

// eq. 13 alone.
template <typename T>
Vec5<T> CentralVelocity(const T* q_prev, const T* q_next, const T& dt) {
  Vec5<T> qd;
  for (int i = 0; i < kNumJoints; ++i) qd(i) = (q_next[i] - q_prev[i]) / (2.0 * dt);
  return qd;
}

// The last node's velocity (docs/conventions.md).
template <typename T>
Vec5<T> BackwardVelocity(const T* q_back2, const T* q_back1, const T* q, const T& dt) {
  Vec5<T> qd;
  for (int i = 0; i < kNumJoints; ++i) {
    qd(i) = (3.0 * q[i] - 4.0 * q_back1[i] + q_back2[i]) / (2.0 * dt);
  }
  return qd;
}

// The receding horizon problem's one-interval grid (eq. 30 with h = 1,
// dt = Tc): x(0) = x(t) is fixed (eq. 32), and eq. 13 at j = 0 with
// qd(0) = qd(t) fixes the ghost node,
//
//   q(-1) = q(1) - 2 Tc qd(t);
//
// the backward difference at node 1 then reads
//
//   qd(1) = (3 q(1) - 4 q(0) + q(-1)) / (2 Tc) = 2 (q(1) - q(t)) / Tc - qd(t).
template <typename T>
void RhcGhostNode(const T* q1, const double* qd0, double horizon_s, T* ghost) {
  for (int i = 0; i < kNumJoints; ++i) ghost[i] = q1[i] - 2.0 * horizon_s * qd0[i];
}
template <typename T>
T RhcEndVelocity(const T& q1, double q0, double qd0, double horizon_s) {
  return 2.0 * (q1 - q0) / horizon_s - qd0;
}

template <typename T>
Vec5<T> ToVec5(const T* v) {
  return Eigen::Map<const Vec5<T>>(v);
}

// The ground reaction (f1h, f1v) at an interior node j of a gait of N
// intervals, by the inverse dynamics of the whole robot with qd(j), qdd(j) of
// eq. 13-14 and no external force (the friction cost's f1h, the normal-force
// constraint's f1v).
template <typename T>
Vec2<T> NodeGroundReaction(const BipedModel& model, int num_intervals, const T* q_prev,
                           const T* q, const T* q_next, const T& duration) {
  const T dt = duration / double(num_intervals);
  Vec5<T> qd, qdd;
  CentralDerivatives(q_prev, q, q_next, dt, &qd, &qdd);
  const Vec2<T> no_force(T(0.0), T(0.0));
  return model.GroundReaction(ToVec5(q), qd, qdd, no_force);
}

// w_j of eq. 15 / eq. 30, a function of the (possibly variable) duration of
// the discretized interval: T for the gait, Tc for the RHC.
class NodeWeight {
 public:
  enum class Horizon { kInfinite, kFinite };
  NodeWeight(int node, int num_intervals, double epsilon, Horizon horizon)
      : node_(node), num_intervals_(num_intervals), log_epsilon_(std::log(epsilon)),
        horizon_(horizon) {
    CHECK_GT(num_intervals, 0);
    CHECK(epsilon > 0.0 && epsilon < 1.0);
  }

  template <typename T>
  T operator()(const T& duration) const {
    using std::exp;
    const T dt = duration / double(num_intervals_);
    T w = exp(log_epsilon_ * double(node_) * dt) * dt;
    if (horizon_ == Horizon::kInfinite) w /= 1.0 - exp(log_epsilon_ * duration);
    return w;
  }

 private:
  int node_;
  int num_intervals_;
  double log_epsilon_;
  Horizon horizon_;
};

// The factor sqrt(w w_j(T)) of a weighted cost term's residual; exactly 0,
// with a zero derivative, for a weight w = 0 (where sqrt has no derivative:
// a Jet would carry inf * 0).
template <typename T>
T SqrtWeight(double w, const NodeWeight& node_weight, const T& duration) {
  using std::sqrt;
  if (w == 0.0) return T(0.0);
  return sqrt(w * node_weight(duration));
}

}  // namespace biped

#endif  // BIPED_RESIDUALS_DISCRETIZATION_H_
