// Dynamics at node j (eq. 18, written as eq. 1):
//
//   v_j = M(q(j)) qdd(j) + h(q(j), qd(j)) - u(j) = 0,     j = 0..N-1,
//
// qd(j), qdd(j) by eq. 13-14 from q(j-1), q(j), q(j+1) and dt = T / N
// (q(-1) is the ghost node that eq. 13 needs at j = 0).  In N*m.  The RHC
// reuses it with N = h = 1, T = Tc.
//
// With Evaluation::kChainRule (the gait problem's; the RHC keeps the
// default) a Jacobian costs the model's work over (q, qd) alone: M and h in
// Jets over those 10 entries, M qdd's derivative in qdd is M itself, and the
// stencil's derivatives (eq. 13-14, dt = T / N) are composed by the chain
// rule (chain_rule.h).  The same derivatives up to round-off.
//
// Parameters: q(j-1) [5], q(j) [5], q(j+1) [5], u(j) [5], T [1].  Values: 5.
#ifndef BIPED_RESIDUALS_DYNAMICS_CONSTRAINT_H_
#define BIPED_RESIDUALS_DYNAMICS_CONSTRAINT_H_

#include <array>
#include <utility>

#include "biped/model.h"
#include "ceres/jet.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class DynamicsConstraint : public EqualToZero<kNumJoints> {
 public:
  static constexpr ConstraintKind kKind = ConstraintKind::kEquality;
  static constexpr int kNumResiduals = kNumJoints;
  using ParameterSizes = std::integer_sequence<int, 5, 5, 5, 5, 1>;

  enum class Evaluation { kDirect, kChainRule };

  DynamicsConstraint(const BipedModel* model, int num_intervals,
                     Evaluation evaluation = Evaluation::kDirect)
      : model_(model), num_intervals_(num_intervals), evaluation_(evaluation) {}

  template <int N>
  bool operator()(const ceres::Jet<double, N>* q_prev, const ceres::Jet<double, N>* q,
                  const ceres::Jet<double, N>* q_next, const ceres::Jet<double, N>* u,
                  const ceres::Jet<double, N>* duration, ceres::Jet<double, N>* defect) const {
    if (evaluation_ == Evaluation::kDirect) {
      return Direct(q_prev, q, q_next, u, duration, defect);
    }
    using Outer = ceres::Jet<double, N>;
    using Inner = ceres::Jet<double, 2 * kNumJoints>;
    const Outer dt = duration[0] / double(num_intervals_);
    Vec5<Outer> qd, qdd;
    CentralDerivatives(q_prev, q, q_next, dt, &qd, &qdd);
    Vec5<Inner> q_in, qd_in;
    for (int i = 0; i < kNumJoints; ++i) {
      q_in(i) = Inner(q[i].a, i);
      qd_in(i) = Inner(qd(i).a, kNumJoints + i);
    }
    Mat5<Inner> M;
    Vec5<Inner> h;
    model_->MassMatrixAndBias(q_in, qd_in, &M, &h);
    for (int k = 0; k < kNumJoints; ++k) {
      Inner v = h(k);
      for (int i = 0; i < kNumJoints; ++i) v += M(k, i) * qdd(i).a;
      Outer d(v.a - u[k].a);
      d.v = -u[k].v;
      for (int i = 0; i < kNumJoints; ++i) {
        d.v += v.v[i] * q[i].v + v.v[kNumJoints + i] * qd(i).v + M(k, i).a * qdd(i).v;
      }
      defect[k] = d;
    }
    return true;
  }

  template <typename T>
  bool operator()(const T* q_prev, const T* q, const T* q_next, const T* u, const T* duration,
                  T* defect) const {
    return Direct(q_prev, q, q_next, u, duration, defect);
  }

 private:
  template <typename T>
  bool Direct(const T* q_prev, const T* q, const T* q_next, const T* u, const T* duration,
              T* defect) const {
    const T dt = duration[0] / double(num_intervals_);
    Vec5<T> qd, qdd;
    CentralDerivatives(q_prev, q, q_next, dt, &qd, &qdd);
    Mat5<T> M;
    Vec5<T> h;
    model_->MassMatrixAndBias(ToVec5(q), qd, &M, &h);
    const Vec5<T> d = M * qdd + h - ToVec5(u);
    for (int i = 0; i < kNumJoints; ++i) defect[i] = d(i);
    return true;
  }

 private:
  const BipedModel* model_;
  int num_intervals_;
  Evaluation evaluation_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_DYNAMICS_CONSTRAINT_H_
