// The stance foot pressed onto the ground at node j with a margin:
//
//   v = f1v(q(j), qd(j), qdd(j)) / 1000 >= f_min / 1000,
//
// the vertical ground reaction by the inverse dynamics of the whole robot
// (BipedModel::GroundReaction, as FrictionCost's f1h), qd(j), qdd(j) of
// eq. 13-14, in kN: the continuation weighs it with the swing foot's heights
// (m), and a violation of 0.1 kN then weighs as one of 0.1 m.  The
// PhysicalValidity check f1v > 0 becomes a constraint the optimum can keep
// (README, "The experiments' gait").
//
// Parameters: q(j-1), q(j), q(j+1) [5 each], T [1].  Values: 1 (kN).
#ifndef BIPED_RESIDUALS_NORMAL_FORCE_CONSTRAINT_H_
#define BIPED_RESIDUALS_NORMAL_FORCE_CONSTRAINT_H_

#include <array>
#include <utility>

#include "biped/model.h"
#include "residuals/constraint.h"
#include "residuals/discretization.h"

namespace biped {

class NormalForceConstraint : public AtLeast<1> {
 public:
  static constexpr ConstraintKind kKind = ConstraintKind::kLowerBound;
  static constexpr int kNumResiduals = 1;
  using ParameterSizes = std::integer_sequence<int, 5, 5, 5, 1>;
  static constexpr double kNewtonsPerUnit = 1000.0;

  NormalForceConstraint(const BipedModel* model, int num_intervals, double min_force_n)
      : AtLeast(min_force_n / kNewtonsPerUnit), model_(model), num_intervals_(num_intervals) {}

  template <typename T>
  bool operator()(const T* q_prev, const T* q, const T* q_next, const T* duration,
                  T* force) const {
    force[0] = NodeGroundReaction(*model_, num_intervals_, q_prev, q, q_next, duration[0])(1) /
               kNewtonsPerUnit;
    return true;
  }

 private:
  const BipedModel* model_;
  int num_intervals_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_NORMAL_FORCE_CONSTRAINT_H_
