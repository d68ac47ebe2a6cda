// What every constraint functor of residuals/ shares.  A constraint functor
// computes values v(x) of the decision variables and states their bounds; it
// never knows how a solver imposes them (that is penalty.h's Penalized<C> for
// Ceres, rows with bounds for IPOPT, and Violation() for the reports):
//
//   kEquality     v(x) = lower  (= upper)                    one row per value
//   kBox          lower <= v(x) <= upper                     two rows per value
//   kLowerBound   v(x) >= lower                              one row per value
//
// read as rows c(x) (ConstraintRows): c = v - lower = 0 for an equality;
// c = (v - upper, lower - v) <= 0 for a box, all upper rows first;
// c = lower - v <= 0 for a lower bound.
//
// A functor C has
//   static constexpr ConstraintKind kKind;
//   static constexpr int kNumResiduals;  // the number of values
//   using ParameterSizes = std::integer_sequence<int, ...>;  // its blocks
//   const std::array<double, kNumResiduals>& lower() const, upper() const;
//   template <typename T> bool operator()(const T* x1, ..., T* values) const;
// so that CreateAutoDiff(new C(...)) is its values' autodiff cost function.
// EqualToZero, AtLeast and JointBox below provide lower() and upper() for the common
// cases.
#ifndef BIPED_RESIDUALS_CONSTRAINT_H_
#define BIPED_RESIDUALS_CONSTRAINT_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "biped/model.h"
#include "ceres/autodiff_cost_function.h"

namespace biped {

enum class ConstraintKind { kEquality, kBox, kLowerBound };

constexpr int NumConstraintRows(ConstraintKind kind, int num_values) {
  return kind == ConstraintKind::kBox ? 2 * num_values : num_values;
}

// The rows c of the table above from the values v.
template <typename T>
void ConstraintRows(ConstraintKind kind, int num_values, const T* v, const double* lower,
                    const double* upper, T* c) {
  for (int i = 0; i < num_values; ++i) {
    switch (kind) {
      case ConstraintKind::kEquality:
        c[i] = v[i] - lower[i];
        break;
      case ConstraintKind::kBox:
        c[i] = v[i] - upper[i];
        c[num_values + i] = lower[i] - v[i];
        break;
      case ConstraintKind::kLowerBound:
        c[i] = lower[i] - v[i];
        break;
    }
  }
}

// How far rows c are from holding (>= 0), in the values' unit.
inline double RowViolation(ConstraintKind kind, int num_rows, const double* c) {
  double violation = 0.0;
  for (int r = 0; r < num_rows; ++r) {
    violation = std::max(violation, kind == ConstraintKind::kEquality ? std::abs(c[r]) : c[r]);
  }
  return violation;
}

// The bounds of an equality, v(x) = 0: a base of the equality functors.
template <int kNumValues>
class EqualToZero {
 public:
  const std::array<double, kNumValues>& lower() const { return zero_; }
  const std::array<double, kNumValues>& upper() const { return zero_; }

 private:
  std::array<double, kNumValues> zero_ = {};
};

// The bounds of a one-sided constraint, every value v(x) >= least: a base of
// the lower-bound functors.
template <int kNumValues>
class AtLeast {
 public:
  explicit AtLeast(double least) {
    lower_.fill(least);
    upper_.fill(std::numeric_limits<double>::infinity());
  }
  const std::array<double, kNumValues>& lower() const { return lower_; }
  const std::array<double, kNumValues>& upper() const { return upper_; }

 private:
  std::array<double, kNumValues> lower_, upper_;
};

// The bounds of a box on 5 values (per joint): a base of the box functors.
class JointBox {
 public:
  JointBox(const Vec5<double>& lower, const Vec5<double>& upper) {
    for (int i = 0; i < kNumJoints; ++i) {
      lower_[i] = lower(i);
      upper_[i] = upper(i);
    }
  }
  const std::array<double, kNumJoints>& lower() const { return lower_; }
  const std::array<double, kNumJoints>& upper() const { return upper_; }

 private:
  std::array<double, kNumJoints> lower_, upper_;
};

// The autodiff cost function of a functor whose residual count is
// F::kNumResiduals and whose parameter blocks are F::ParameterSizes.  Takes
// ownership of the functor.
template <typename F, int... kSizes>
ceres::CostFunction* CreateAutoDiff(F* functor, std::integer_sequence<int, kSizes...>) {
  return new ceres::AutoDiffCostFunction<F, F::kNumResiduals, kSizes...>(functor);
}
template <typename F>
ceres::CostFunction* CreateAutoDiff(F* functor) {
  return CreateAutoDiff(functor, typename F::ParameterSizes());
}

}  // namespace biped

#endif  // BIPED_RESIDUALS_CONSTRAINT_H_
