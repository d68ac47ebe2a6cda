// Augmented-Lagrangian relaxation of one block of constraints, shared by every
// constraint residual (dynamics eq. 18, periodicity eq. 21, the derived
// inequalities of eq. 22 and 24).  With multipliers lambda and weight rho,
//
//   equality   c(x) = 0:    r = sqrt(rho) (c + lambda / rho)
//   inequality c(x) <= 0:   r = sqrt(rho) max(0, c + lambda / rho)
//
// so that r^T r / 2 = lambda^T c + rho |c|^2 / 2 + const where active: the
// classical method of multipliers, whose least-squares form Ceres minimizes.
// Between solves the formulation updates lambda <- lambda + rho c (projected
// onto lambda >= 0 for inequalities) and raises rho (continuation); with
// lambda = 0 it is a plain quadratic penalty (the RHC).
//
// The residual functors hold a const pointer to their Penalty; its owner
// changes rho and lambda between solves, never during one.
#ifndef BIPED_RESIDUALS_PENALTY_H_
#define BIPED_RESIDUALS_PENALTY_H_

#include <algorithm>
#include <array>
#include <cmath>

#include "glog/logging.h"

namespace biped {

enum class ConstraintKind { kEquality, kInequality };

template <int kSize>
class Penalty {
 public:
  explicit Penalty(ConstraintKind kind, double rho = 1.0) : kind_(kind) {
    SetRho(rho);
    lambda_.fill(0.0);
  }

  ConstraintKind kind() const { return kind_; }
  double rho() const { return rho_; }
  const std::array<double, kSize>& lambda() const { return lambda_; }

  void SetRho(double rho) {
    CHECK_GT(rho, 0.0);
    rho_ = rho;
    sqrt_rho_ = std::sqrt(rho);
  }

  // The method of multipliers' update at the constraint values c.
  void UpdateMultipliers(const double* c) {
    for (int i = 0; i < kSize; ++i) {
      lambda_[i] += rho_ * c[i];
      if (kind_ == ConstraintKind::kInequality) lambda_[i] = std::max(0.0, lambda_[i]);
    }
  }
  void ResetMultipliers() { lambda_.fill(0.0); }

  // Residuals from constraint values.
  template <typename T>
  void Apply(const T* c, T* residual) const {
    for (int i = 0; i < kSize; ++i) {
      T shifted = c[i] + lambda_[i] / rho_;
      if (kind_ == ConstraintKind::kInequality && shifted < 0.0) shifted = T(0.0);
      residual[i] = sqrt_rho_ * shifted;
    }
  }

  // How far c is from satisfying the constraint (>= 0).
  static double Violation(ConstraintKind kind, const double* c) {
    double v = 0.0;
    for (int i = 0; i < kSize; ++i) {
      v = std::max(v, kind == ConstraintKind::kEquality ? std::abs(c[i]) : c[i]);
    }
    return v;
  }

 private:
  ConstraintKind kind_;
  double rho_ = 1.0;
  double sqrt_rho_ = 1.0;
  std::array<double, kSize> lambda_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_PENALTY_H_
