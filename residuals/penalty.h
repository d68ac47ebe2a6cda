// The augmented-Lagrangian relaxation that Ceres minimizes in place of a
// constraint (constraint.h).  With multipliers lambda and weight rho on the
// rows c of the constraint,
//
//   equality row     c = 0:    r = sqrt(rho) (c + lambda / rho)
//   inequality row   c <= 0:   r = sqrt(rho) max(0, c + lambda / rho)
//
// so that r^T r / 2 = lambda^T c + rho |c|^2 / 2 + const where active: the
// method of multipliers in least-squares form.  Between solves the owner
// updates lambda <- lambda + rho c (projected onto lambda >= 0 for the
// inequality rows) and may raise rho (continuation); the RHC updates once per
// control step.
//
// Penalty holds rho and lambda of one block; Penalized<C> is the residual
// functor that applies it to a constraint functor C, the only place where a
// constraint becomes a penalty.  The functor reads its Penalty through a
// const pointer: the owner changes rho and lambda between solves, never
// during one.
#ifndef BIPED_RESIDUALS_PENALTY_H_
#define BIPED_RESIDUALS_PENALTY_H_

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "glog/logging.h"
#include "residuals/constraint.h"

namespace biped {

class Penalty {
 public:
  Penalty(ConstraintKind kind, int num_values, double rho = 1.0)
      : kind_(kind), lambda_(NumConstraintRows(kind, num_values), 0.0) {
    SetRho(rho);
  }

  int num_rows() const { return static_cast<int>(lambda_.size()); }
  double rho() const { return rho_; }
  const std::vector<double>& lambda() const { return lambda_; }

  void SetRho(double rho) {
    CHECK_GT(rho, 0.0);
    rho_ = rho;
    sqrt_rho_ = std::sqrt(rho);
  }

  // Replaces the multipliers (a warm start from another solve's), one per row;
  // an inequality row's must be >= 0.
  void SetMultipliers(const std::vector<double>& lambda) {
    CHECK_EQ(static_cast<int>(lambda.size()), num_rows());
    for (const double l : lambda) CHECK(!IsInequalityRow() || l >= 0.0) << "lambda " << l;
    lambda_ = lambda;
  }

  // The method of multipliers' update at the constraint's rows c.
  void UpdateMultipliers(const double* c) {
    for (int r = 0; r < num_rows(); ++r) {
      lambda_[r] += rho_ * c[r];
      if (IsInequalityRow()) lambda_[r] = std::max(0.0, lambda_[r]);
    }
  }

  // Residuals from the rows c.
  template <typename T>
  void Apply(const T* c, T* residual) const {
    for (int r = 0; r < num_rows(); ++r) {
      T shifted = c[r] + lambda_[r] / rho_;
      if (IsInequalityRow() && shifted < 0.0) shifted = T(0.0);
      residual[r] = sqrt_rho_ * shifted;
    }
  }

 private:
  bool IsInequalityRow() const { return kind_ != ConstraintKind::kEquality; }

  ConstraintKind kind_;
  double rho_ = 1.0;
  double sqrt_rho_ = 1.0;
  std::vector<double> lambda_;
};

// r = the penalty of C's rows (above).  Parameters: C's.  Residuals:
// NumConstraintRows(C::kKind, C::kNumResiduals).
template <typename C>
class Penalized {
 public:
  static constexpr int kNumResiduals = NumConstraintRows(C::kKind, C::kNumResiduals);
  using ParameterSizes = typename C::ParameterSizes;

  Penalized(const C& constraint, const Penalty* penalty)
      : constraint_(constraint), penalty_(penalty) {
    CHECK_EQ(penalty_->num_rows(), kNumResiduals);
  }

  // (const T* x1, ..., const T* xn, T* residual)
  template <typename... Args>
  bool operator()(Args... args) const {
    return Evaluate(std::make_index_sequence<sizeof...(Args) - 1>(), std::make_tuple(args...));
  }

  static ceres::CostFunction* Create(const C& constraint, const Penalty* penalty) {
    return CreateAutoDiff(new Penalized(constraint, penalty));
  }

 private:
  template <std::size_t... kParameters, typename Tuple>
  bool Evaluate(std::index_sequence<kParameters...>, const Tuple& args) const {
    auto* residual = std::get<sizeof...(kParameters)>(args);
    using T = std::remove_pointer_t<decltype(residual)>;
    T values[C::kNumResiduals];
    if (!constraint_(std::get<kParameters>(args)..., values)) return false;
    T rows[kNumResiduals];
    ConstraintRows(C::kKind, C::kNumResiduals, values, constraint_.lower().data(),
                   constraint_.upper().data(), rows);
    penalty_->Apply(rows, residual);
    return true;
  }

  C constraint_;
  const Penalty* penalty_;
};

}  // namespace biped

#endif  // BIPED_RESIDUALS_PENALTY_H_
