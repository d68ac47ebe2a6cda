// The joint-angle box of eq. 22 (Table 2's x_min, x_max on q) at one node, as
// a pair of one-sided constraints per joint:
//
//   c = (q(j) - q_max, q_min - q(j)) <= 0.
//
// The box could be Ceres parameter bounds, but the optimum presses both knees
// against theirs (stance knee straight, swing knee straight before impact),
// and Ceres' projected trust-region steps crawl along active bounds
// (ceres-solver issue #187; measured here: stages stall at the iteration
// limit with step ratios near 1e-3).  As augmented-Lagrangian residuals the
// active bounds cost nothing special; the continuation drives their violation
// below the tolerance like every other constraint.
//
// Parameters: q(j) [5].  Residuals: 10.
#ifndef BIPED_RESIDUALS_JOINT_LIMIT_RESIDUAL_H_
#define BIPED_RESIDUALS_JOINT_LIMIT_RESIDUAL_H_

#include "biped/model.h"
#include "ceres/autodiff_cost_function.h"
#include "residuals/penalty.h"

namespace biped {

class JointLimitResidual {
 public:
  static constexpr int kNumResiduals = 2 * kNumJoints;
  using PenaltyType = Penalty<kNumResiduals>;

  JointLimitResidual(const Vec5<double>& q_min, const Vec5<double>& q_max,
                     const PenaltyType* penalty)
      : q_min_(q_min), q_max_(q_max), penalty_(penalty) {}

  template <typename T>
  void Constraint(const T* q, T* c) const {
    for (int i = 0; i < kNumJoints; ++i) {
      c[i] = q[i] - q_max_(i);
      c[kNumJoints + i] = q_min_(i) - q[i];
    }
  }

  template <typename T>
  bool operator()(const T* q, T* residual) const {
    T c[kNumResiduals];
    Constraint(q, c);
    penalty_->Apply(c, residual);
    return true;
  }

  static ceres::AutoDiffCostFunction<JointLimitResidual, kNumResiduals, 5>* Create(
      const Vec5<double>& q_min, const Vec5<double>& q_max, const PenaltyType* penalty) {
    return new ceres::AutoDiffCostFunction<JointLimitResidual, kNumResiduals, 5>(
        new JointLimitResidual(q_min, q_max, penalty));
  }

 private:
  Vec5<double> q_min_;
  Vec5<double> q_max_;
  const PenaltyType* penalty_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_JOINT_LIMIT_RESIDUAL_H_
