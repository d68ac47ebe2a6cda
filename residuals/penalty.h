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
// A Gauss-Newton model does not see an inequality row that is inactive at
// the current point; a step that crosses it is rejected, often far from the
// point (the swing foot's height: README, "Speed").  Penalty can therefore
// track its rows' shifted values c + lambda / rho at the current point (the
// last Jacobian evaluation) and at Ceres' candidate (the last value-only
// evaluation), and hold the rows a rejected candidate crossed: a held row is
// not clipped at 0 (an equality's residual, so the model carries its
// linearization) until the owner releases it (GaitProblemOptions::
// hold_crossed_rows).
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
      if (tracking_) Record(shifted, r);
      if (IsInequalityRow() && shifted < 0.0 && !(held_.size() && held_[r])) shifted = T(0.0);
      residual[r] = sqrt_rho_ * shifted;
    }
  }

  // Starts (or stops) recording the rows at the point and the candidate; an
  // equality block has nothing to cross.  Stopping releases every row.
  void TrackCrossings(bool on) {
    tracking_ = on && IsInequalityRow();
    at_point_.assign(tracking_ ? num_rows() : 0, 0.0);
    at_candidate_.assign(tracking_ ? num_rows() : 0, 0.0);
    held_.clear();
  }

  // Holds the rows inactive at the point and active at the candidate (only
  // those); returns whether there are any.
  bool HoldCrossedRows() {
    held_.clear();
    if (!tracking_) return false;
    for (int r = 0; r < num_rows(); ++r) {
      if (at_point_[r] < 0.0 && at_candidate_[r] > 0.0) {
        if (held_.empty()) held_.assign(num_rows(), 0);
        held_[r] = 1;
      }
    }
    return !held_.empty();
  }

  void ReleaseRows() { held_.clear(); }

 private:
  bool IsInequalityRow() const { return kind_ != ConstraintKind::kEquality; }

  // Ceres evaluates a candidate's cost in doubles and a point's Jacobian in
  // Jets.
  template <typename T>
  void Record(const T& shifted, int r) const {
    if constexpr (std::is_same_v<T, double>) {
      at_candidate_[r] = shifted;
    } else {
      at_point_[r] = shifted.a;
    }
  }

  ConstraintKind kind_;
  double rho_ = 1.0;
  double sqrt_rho_ = 1.0;
  std::vector<double> lambda_;
  bool tracking_ = false;
  // Written by Apply during a solve: one block's rows, evaluated by one
  // thread at a time.
  mutable std::vector<double> at_point_, at_candidate_;
  std::vector<char> held_;  // empty: none held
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
