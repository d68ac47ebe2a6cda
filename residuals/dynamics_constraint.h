// Dynamics at node j (eq. 18, written as eq. 1):
//
//   v_j = M(q(j)) qdd(j) + h(q(j), qd(j)) - u(j) = 0,     j = 0..N-1,
//
// qd(j), qdd(j) by eq. 13-14 from q(j-1), q(j), q(j+1) and dt = T / N
// (q(-1) is the ghost node that eq. 13 needs at j = 0).  In N*m.  The RHC
// reuses it with N = h = 1, T = Tc.
//
// Parameters: q(j-1) [5], q(j) [5], q(j+1) [5], u(j) [5], T [1].  Values: 5.
#ifndef BIPED_RESIDUALS_DYNAMICS_CONSTRAINT_H_
#define BIPED_RESIDUALS_DYNAMICS_CONSTRAINT_H_

#include <array>
#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class DynamicsConstraint : public EqualToZero<kNumJoints> {
 public:
  static constexpr ConstraintKind kKind = ConstraintKind::kEquality;
  static constexpr int kNumResiduals = kNumJoints;
  using ParameterSizes = std::integer_sequence<int, 5, 5, 5, 5, 1>;

  DynamicsConstraint(const BipedModel* model, int num_intervals)
      : model_(model), num_intervals_(num_intervals) {}

  template <typename T>
  bool operator()(const T* q_prev, const T* q, const T* q_next, const T* u, const T* duration,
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
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_DYNAMICS_CONSTRAINT_H_
