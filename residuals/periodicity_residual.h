// Periodicity of the gait (eq. 21): the state after the impact that ends the
// step is the state the step began with,
//
//   c = x(0) - Delta(x(N)) = 0,     x = (q, qd),  Delta of eq. 4,
//
// with qd(0) = (q(1) - q(-1)) / (2 dt) by eq. 13 (q(-1) is the ghost node
// eq. 13 needs at j = 0; this constraint is what ties it down) and
// qd(N) = (3 q(N) - 4 q(N-1) + q(N-2)) / (2 dt), the backward difference of
// the trajectory itself (docs/conventions.md): nothing free enters qd(N).
//
// Parameters: q(-1), q(0), q(1), q(N-2), q(N-1), q(N) [5 each], T [1].
// Residuals: 10 (q in rad, then qd in rad/s).
#ifndef BIPED_RESIDUALS_PERIODICITY_RESIDUAL_H_
#define BIPED_RESIDUALS_PERIODICITY_RESIDUAL_H_

#include "biped/model.h"
#include "ceres/autodiff_cost_function.h"
#include "residuals/discretization.h"
#include "residuals/penalty.h"

namespace biped {

class PeriodicityResidual {
 public:
  static constexpr int kNumResiduals = 2 * kNumJoints;
  using PenaltyType = Penalty<kNumResiduals>;

  PeriodicityResidual(const BipedModel* model, int num_intervals, const PenaltyType* penalty)
      : model_(model), num_intervals_(num_intervals), penalty_(penalty) {}

  template <typename T>
  void Constraint(const T* q_ghost, const T* q0, const T* q1, const T* q_back2,
                  const T* q_back1, const T* q_end, const T* duration, T* c) const {
    const T dt = duration[0] / double(num_intervals_);
    const Vec5<T> qd0 = CentralVelocity(q_ghost, q1, dt);
    const Vec5<T> qd_end = BackwardVelocity(q_back2, q_back1, q_end, dt);
    const ImpactResult<T> impact = model_->Impact(ToVec5(q_end), qd_end);
    for (int i = 0; i < kNumJoints; ++i) {
      c[i] = q0[i] - impact.q_plus(i);
      c[kNumJoints + i] = qd0(i) - impact.qd_plus(i);
    }
  }

  template <typename T>
  bool operator()(const T* q_ghost, const T* q0, const T* q1, const T* q_back2,
                  const T* q_back1, const T* q_end, const T* duration, T* residual) const {
    T c[kNumResiduals];
    Constraint(q_ghost, q0, q1, q_back2, q_back1, q_end, duration, c);
    penalty_->Apply(c, residual);
    return true;
  }

  static ceres::AutoDiffCostFunction<PeriodicityResidual, kNumResiduals, 5, 5, 5, 5, 5, 5, 1>*
  Create(const BipedModel* model, int num_intervals, const PenaltyType* penalty) {
    return new ceres::AutoDiffCostFunction<PeriodicityResidual, kNumResiduals, 5, 5, 5, 5, 5, 5,
                                           1>(
        new PeriodicityResidual(model, num_intervals, penalty));
  }

 private:
  const BipedModel* model_;
  int num_intervals_;
  const PenaltyType* penalty_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_PERIODICITY_RESIDUAL_H_
