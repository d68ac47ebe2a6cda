#include "biped/ipopt_gait_nlp.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

#include "IpIpoptApplication.hpp"
#include "IpSolveStatistics.hpp"
#include "IpTNLP.hpp"
#include "ceres/jet.h"
#include "glog/logging.h"
#include "residuals/discretization.h"
#include "residuals/dynamics_residual.h"
#include "residuals/friction_cost.h"
#include "residuals/joint_rate_bound_residual.h"
#include "residuals/periodicity_residual.h"
#include "residuals/speed_cost.h"
#include "residuals/swing_foot_height_residual.h"
#include "residuals/torque_cost.h"

namespace biped {
namespace {

using Ipopt::Index;
using Ipopt::Number;
using Clock = std::chrono::steady_clock;

// Beyond IPOPT's nlp_lower_bound_inf / nlp_upper_bound_inf (-+1e19): no bound.
constexpr double kNoBound = 2e19;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Relative step of the Hessian's forward differences of exact gradients:
// the error is O(step) in truncation plus O(eps / step) in round-off,
// balanced at step = sqrt(eps) (~1.5e-8, so ~1e-8 relative error).
double HessianStep() {
  static const double step = std::sqrt(std::numeric_limits<double>::epsilon());
  return step;
}

// The scalar type a generic block function is called with.
template <typename Pointer>
using ScalarOf = std::remove_const_t<std::remove_pointer_t<Pointer>>;

// A few rows of the NLP (or one term of the objective) that read a few
// entries ("columns") of x: one functor at one node.
class NlpBlock {
 public:
  NlpBlock(std::vector<int> columns, int num_rows)
      : columns_(std::move(columns)), num_rows_(num_rows),
        constant_slope_(columns_.size(), false) {}
  virtual ~NlpBlock() = default;

  const std::vector<int>& columns() const { return columns_; }
  int num_columns() const { return static_cast<int>(columns_.size()); }
  int num_rows() const { return num_rows_; }

  // The rows enter affinely with a constant slope in these local columns, so
  // they add nothing to the Hessian (the dynamics in u(j)).
  void SetConstantSlope(int first, int count) {
    for (int a = first; a < first + count; ++a) constant_slope_[a] = true;
  }
  bool constant_slope(int a) const { return constant_slope_[a]; }

  // y = rows(x), x the block's columns.
  virtual void Values(const double* x, double* y) const = 0;
  // y and dy/dx by ceres::Jet, row-major num_rows x num_columns.
  virtual void Jacobian(const double* x, double* y, double* jacobian) const = 0;

  // d/dx sum_r w_r y_r(x).
  void WeightedGradient(const double* x, const double* w, double* gradient) const {
    const int k = num_columns();
    std::vector<double> y(num_rows_), jacobian(num_rows_ * k);
    Jacobian(x, y.data(), jacobian.data());
    std::fill(gradient, gradient + k, 0.0);
    for (int r = 0; r < num_rows_; ++r) {
      for (int a = 0; a < k; ++a) gradient[a] += w[r] * jacobian[r * k + a];
    }
  }

  // d2/dx2 sum_r w_r y_r(x), k x k row-major, by forward differences of the
  // exact gradient along the columns `vary` marks (one gradient per column,
  // plus one at x); the others' rows are mirrored from their columns (or zero
  // when neither varies).  Forward rather than central differences: half the
  // gradients, and 1e-8 relative error is far below what a Newton step needs.
  void WeightedHessian(const double* x, const double* w, const std::vector<bool>& vary,
                       double* hessian) const {
    const int k = num_columns();
    std::vector<double> shifted(x, x + k), at_x(k), plus(k);
    std::fill(hessian, hessian + k * k, 0.0);
    WeightedGradient(x, w, at_x.data());
    for (int b = 0; b < k; ++b) {
      if (!vary[b]) continue;
      shifted[b] = x[b] + HessianStep() * std::max(1.0, std::abs(x[b]));
      const double step = shifted[b] - x[b];  // as represented
      WeightedGradient(shifted.data(), w, plus.data());
      shifted[b] = x[b];
      for (int c = 0; c < k; ++c) hessian[b * k + c] = (plus[c] - at_x[c]) / step;
    }
    for (int b = 0; b < k; ++b) {
      for (int c = b + 1; c < k; ++c) {
        double& bc = hessian[b * k + c];
        double& cb = hessian[c * k + b];
        if (vary[b] && vary[c]) {
          bc = cb = 0.5 * (bc + cb);
        } else if (vary[b]) {
          cb = bc;
        } else if (vary[c]) {
          bc = cb;
        }
      }
    }
  }

 private:
  std::vector<int> columns_;
  int num_rows_;
  std::vector<bool> constant_slope_;
};

// A block whose rows are the generic function fn(const T* x, T* y), called
// with double and with ceres::Jet<double, kColumns>.
template <int kColumns, int kRows, typename Fn>
class TypedBlock final : public NlpBlock {
 public:
  TypedBlock(std::vector<int> columns, Fn fn) : NlpBlock(std::move(columns), kRows), fn_(fn) {
    CHECK_EQ(num_columns(), kColumns);
  }

  void Values(const double* x, double* y) const override { fn_(x, y); }

  void Jacobian(const double* x, double* y, double* jacobian) const override {
    using Jet = ceres::Jet<double, kColumns>;
    std::array<Jet, kColumns> xj;
    for (int a = 0; a < kColumns; ++a) xj[a] = Jet(x[a], a);
    std::array<Jet, kRows> yj;
    fn_(xj.data(), yj.data());
    for (int r = 0; r < kRows; ++r) {
      y[r] = yj[r].a;
      for (int a = 0; a < kColumns; ++a) jacobian[r * kColumns + a] = yj[r].v[a];
    }
  }

 private:
  Fn fn_;
};

template <int kColumns, int kRows, typename Fn>
std::unique_ptr<NlpBlock> MakeBlock(std::vector<int> columns, Fn fn) {
  return std::make_unique<TypedBlock<kColumns, kRows, Fn>>(std::move(columns), fn);
}

// The NLP of ipopt_gait_nlp.h.  Rows are ordered dynamics (5 N), periodicity
// (5), joint rates (5 (N + 1)), foot heights (N - 1).
class GaitNlp : public Ipopt::TNLP {
 public:
  GaitNlp(const BipedModel& model, const GaitProblem& problem, IpoptHessian hessian);

  // TNLP.
  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override;
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L,
                          Number* z_U, Index m, bool init_lambda, Number* lambda) override;
  bool eval_f(Index n, const Number* x, bool new_x, Number& obj_value) override;
  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f) override;
  bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) override;
  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac, Index* iRow,
                  Index* jCol, Number* values) override;
  bool eval_h(Index n, const Number* x, bool new_x, Number obj_factor, Index m,
              const Number* lambda, bool new_lambda, Index nele_hess, Index* iRow, Index* jCol,
              Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x,
                         const Number* z_L, const Number* z_U, Index m, const Number* g,
                         const Number* lambda, Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  int num_variables() const { return static_cast<int>(x_lower_.size()); }
  int num_constraints() const { return static_cast<int>(g_lower_.size()); }
  const std::vector<double>& start() const { return start_; }
  const std::vector<double>& final_x() const { return final_x_; }
  double evaluation_time_s() const { return evaluation_time_s_; }
  double hessian_time_s() const { return hessian_time_s_; }
  double constraint_violation_tolerance() const { return constraint_violation_tolerance_; }

  double Objective(const double* x) const;
  void Constraints(const double* x, double* g) const;
  // The most any row of `family` violates its bounds at g, unscaled.
  double FamilyViolation(const std::vector<double>& g, int family) const;

  // x of the problem's variables, and back.
  std::vector<double> Pack(const GaitVariables& v) const;
  GaitVariables Unpack(const double* x) const;

 private:
  struct Entry {
    std::unique_ptr<NlpBlock> block;
    int family = -1;     // ConstraintFamily; -1 for a term of the objective
    int first_row = -1;
    double scale = 1.0;  // on the rows: constraint_violation_tolerance_ / the family's
    std::vector<bool> vary;         // columns the Hessian differentiates along
    std::vector<int> jacobian_index;  // [r * k + a] -> entry of IPOPT's Jacobian
    std::vector<int> hessian_index;   // [a * k + c] -> entry (lower triangle) or -1
  };

  int QIndex(int j) const { return kNumJoints * (j + 1); }  // j = -1..N
  int UIndex(int j) const { return kNumJoints * (num_intervals_ + 2 + j); }
  int TIndex() const { return kNumJoints * (2 * num_intervals_ + 2); }
  // The columns of whole nodes (5 entries each from each start), then T.
  std::vector<int> Columns(std::initializer_list<int> node_starts) const;
  void AddConstraint(std::unique_ptr<NlpBlock> block, int family, const double* lower,
                     const double* upper, double tolerance);
  void BuildStructure();
  std::vector<double> Gather(const Entry& e, const double* x) const;

  int num_intervals_;
  IpoptHessian hessian_;
  double constraint_violation_tolerance_ = 0.0;
  std::vector<Entry> cost_;
  std::vector<Entry> constraints_;
  std::vector<double> x_lower_, x_upper_, g_lower_, g_upper_, start_, final_x_;
  std::vector<int> jacobian_rows_, jacobian_cols_, hessian_rows_, hessian_cols_;
  double evaluation_time_s_ = 0.0;
  double hessian_time_s_ = 0.0;
};

GaitNlp::GaitNlp(const BipedModel& model, const GaitProblem& problem, IpoptHessian hessian)
    : num_intervals_(problem.options().num_intervals), hessian_(hessian) {
  const GaitProblemOptions& o = problem.options();
  const int n = num_intervals_;
  const StateBounds& sb = o.state_bounds;
  const TorqueBounds& tb = o.torque_bounds;
  constraint_violation_tolerance_ = std::min(
      {o.dynamics_tolerance_nm, o.periodicity_tolerance, o.inequality_tolerance});

  // Variables and their bounds.  q(0), q(N) and single-valued torques (u1)
  // get equal bounds: IPOPT makes them parameters.
  const GaitVariables guess = problem.Variables();
  start_ = Pack(guess);
  x_lower_.assign(start_.size(), -kNoBound);
  x_upper_.assign(start_.size(), kNoBound);
  for (const int j : {0, n}) {
    for (int i = 0; i < kNumJoints; ++i) {
      const int k = QIndex(j) + i;
      x_lower_[k] = x_upper_[k] = start_[k];
    }
  }
  for (int j = 1; j < n; ++j) {  // q(-1) is a ghost, not a state: no box
    for (int i = 0; i < kNumJoints; ++i) {
      x_lower_[QIndex(j) + i] = sb.q_min(i);
      x_upper_[QIndex(j) + i] = sb.q_max(i);
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < kNumJoints; ++i) {
      x_lower_[UIndex(j) + i] = tb.u_min(i);
      x_upper_[UIndex(j) + i] = tb.u_max(i);
    }
  }
  x_lower_[TIndex()] = o.min_duration_s;
  x_upper_[TIndex()] = o.max_duration_s;

  // Objective, eq. 15-16: one term per node, the sum of squares of the three
  // cost functors' residuals, J1 = sum r^T r as in GaitProblem::CostJ1().
  for (int j = 0; j < n; ++j) {
    const NodeWeight w(j, n, o.epsilon, NodeWeight::Horizon::kInfinite);
    const TorqueCost torque(w, o.wu);
    const SpeedCost speed(&model, n, w, o.wv, o.vd_mps);
    const FrictionCost friction(&model, n, w, o.wr);
    auto term = [torque, speed, friction](const auto* x, auto* y) {
      using T = ScalarOf<decltype(x)>;
      constexpr int kNumResiduals = TorqueCost::kNumResiduals + 2;
      std::array<T, kNumResiduals> r;
      torque(x + 3 * kNumJoints, x + 4 * kNumJoints, r.data());
      speed(x, x + kNumJoints, x + 2 * kNumJoints, x + 4 * kNumJoints,
            r.data() + TorqueCost::kNumResiduals);
      friction(x, x + kNumJoints, x + 2 * kNumJoints, x + 4 * kNumJoints,
               r.data() + TorqueCost::kNumResiduals + 1);
      T sum(0.0);
      for (const T& ri : r) sum += ri * ri;
      y[0] = sum;
    };
    Entry e;
    e.block = MakeBlock<4 * kNumJoints + 1, 1>(
        Columns({QIndex(j - 1), QIndex(j), QIndex(j + 1), UIndex(j)}), term);
    cost_.push_back(std::move(e));
  }

  // Dynamics, eq. 18.  The functors' Constraint() never reads the penalty.
  const std::array<double, kNumJoints> zero = {};
  for (int j = 0; j < n; ++j) {
    const DynamicsResidual dynamics(&model, n, nullptr);
    auto rows = [dynamics](const auto* x, auto* y) {
      dynamics.Constraint(x, x + kNumJoints, x + 2 * kNumJoints, x + 3 * kNumJoints,
                          x + 4 * kNumJoints, y);
    };
    auto block = MakeBlock<4 * kNumJoints + 1, kNumJoints>(
        Columns({QIndex(j - 1), QIndex(j), QIndex(j + 1), UIndex(j)}), rows);
    block->SetConstantSlope(3 * kNumJoints, kNumJoints);  // ... - u(j)
    AddConstraint(std::move(block), kDynamics, zero.data(), zero.data(),
                  o.dynamics_tolerance_nm);
  }

  // Periodicity, eq. 21: the velocity half (see the header for the positions).
  {
    const PeriodicityResidual periodicity(&model, n, nullptr);
    auto rows = [periodicity](const auto* x, auto* y) {
      using T = ScalarOf<decltype(x)>;
      std::array<T, PeriodicityResidual::kNumResiduals> c;
      periodicity.Constraint(x, x + kNumJoints, x + 2 * kNumJoints, x + 3 * kNumJoints,
                             x + 4 * kNumJoints, x + 5 * kNumJoints, x + 6 * kNumJoints,
                             c.data());
      for (int i = 0; i < kNumJoints; ++i) y[i] = c[kNumJoints + i];
    };
    AddConstraint(MakeBlock<6 * kNumJoints + 1, kNumJoints>(
                      Columns({QIndex(-1), QIndex(0), QIndex(1), QIndex(n - 2),
                               QIndex(n - 1), QIndex(n)}),
                      rows),
                  kPeriodicity, zero.data(), zero.data(), o.periodicity_tolerance);
  }

  // The qd box, eq. 22, at j = 0..N.  The functor gives qd - qd_max and
  // qd_min - qd; IPOPT takes the first as one two-sided row,
  // qd_min - qd_max <= qd - qd_max <= 0, instead of two one-sided ones.
  std::array<double, kNumJoints> rate_lower;
  for (int i = 0; i < kNumJoints; ++i) rate_lower[i] = sb.qd_min(i) - sb.qd_max(i);
  for (int j = 0; j <= n; ++j) {
    const bool last = j == n;
    const JointRateBoundResidual rate(
        n, last ? JointRateBoundResidual::Stencil::kBackward
                : JointRateBoundResidual::Stencil::kCentral,
        sb.qd_min, sb.qd_max, nullptr);
    auto rows = [rate](const auto* x, auto* y) {
      using T = ScalarOf<decltype(x)>;
      std::array<T, JointRateBoundResidual::kNumResiduals> c;
      rate.Constraint(x, x + kNumJoints, x + 2 * kNumJoints, x + 3 * kNumJoints, c.data());
      for (int i = 0; i < kNumJoints; ++i) y[i] = c[i];
    };
    const std::vector<int> columns =
        last ? Columns({QIndex(n - 2), QIndex(n - 1), QIndex(n)})
             : Columns({QIndex(j - 1), QIndex(j), QIndex(j + 1)});
    AddConstraint(MakeBlock<3 * kNumJoints + 1, kNumJoints>(columns, rows), kJointRate,
                  rate_lower.data(), zero.data(), o.inequality_tolerance);
  }

  // The swing foot: eq. 24 at N/2, above the ground (and the landing
  // clearance) at the other interior nodes: h_min - p2v <= 0.
  const double no_lower = -kNoBound;
  for (int j = 1; j < n; ++j) {
    const SwingFootHeightResidual height(&model, problem.MinimumFootHeight(j), nullptr);
    auto rows = [height](const auto* x, auto* y) { height.Constraint(x, y); };
    std::vector<int> columns = Columns({QIndex(j)});
    columns.pop_back();  // no T
    AddConstraint(MakeBlock<kNumJoints, 1>(std::move(columns), rows), kFootHeight, &no_lower,
                  zero.data(), o.inequality_tolerance);
  }
  BuildStructure();
}

std::vector<int> GaitNlp::Columns(std::initializer_list<int> node_starts) const {
  std::vector<int> columns;
  for (const int start : node_starts) {
    for (int i = 0; i < kNumJoints; ++i) columns.push_back(start + i);
  }
  columns.push_back(TIndex());
  return columns;
}

void GaitNlp::AddConstraint(std::unique_ptr<NlpBlock> block, int family, const double* lower,
                            const double* upper, double tolerance) {
  Entry e;
  e.family = family;
  e.first_row = num_constraints();
  e.scale = constraint_violation_tolerance_ / tolerance;
  for (int r = 0; r < block->num_rows(); ++r) {
    g_lower_.push_back(lower[r] <= -kNoBound ? -kNoBound : e.scale * lower[r]);
    g_upper_.push_back(e.scale * upper[r]);
  }
  e.block = std::move(block);
  constraints_.push_back(std::move(e));
}

void GaitNlp::BuildStructure() {
  std::map<std::pair<int, int>, int> jacobian, hessian;
  auto index = [](std::map<std::pair<int, int>, int>* entries, int row, int col) {
    const auto inserted = entries->emplace(std::make_pair(row, col), entries->size());
    return inserted.first->second;
  };
  auto fixed = [this](int col) { return x_lower_[col] == x_upper_[col]; };
  auto structure = [&](Entry* e) {
    const std::vector<int>& cols = e->block->columns();
    const int k = e->block->num_columns();
    e->vary.resize(k);
    for (int a = 0; a < k; ++a) e->vary[a] = !fixed(cols[a]) && !e->block->constant_slope(a);
    if (e->family >= 0) {
      for (int r = 0; r < e->block->num_rows(); ++r) {
        for (int a = 0; a < k; ++a) {
          e->jacobian_index.push_back(index(&jacobian, e->first_row + r, cols[a]));
        }
      }
    }
    // Lower triangle (row >= col); a column repeated within the block (small
    // N) maps several local pairs onto one entry, whose values then add up.
    for (int a = 0; a < k; ++a) {
      for (int c = 0; c < k; ++c) {
        e->hessian_index.push_back(cols[a] >= cols[c] ? index(&hessian, cols[a], cols[c]) : -1);
      }
    }
  };
  for (Entry& e : cost_) structure(&e);
  for (Entry& e : constraints_) structure(&e);
  jacobian_rows_.resize(jacobian.size());
  jacobian_cols_.resize(jacobian.size());
  for (const auto& [key, i] : jacobian) {
    jacobian_rows_[i] = key.first;
    jacobian_cols_[i] = key.second;
  }
  hessian_rows_.resize(hessian.size());
  hessian_cols_.resize(hessian.size());
  for (const auto& [key, i] : hessian) {
    hessian_rows_[i] = key.first;
    hessian_cols_[i] = key.second;
  }
}

std::vector<double> GaitNlp::Gather(const Entry& e, const double* x) const {
  std::vector<double> local;
  local.reserve(e.block->num_columns());
  for (const int col : e.block->columns()) local.push_back(x[col]);
  return local;
}

std::vector<double> GaitNlp::Pack(const GaitVariables& v) const {
  const int n = num_intervals_;
  std::vector<double> x(TIndex() + 1);
  for (int j = -1; j <= n; ++j) {
    for (int i = 0; i < kNumJoints; ++i) x[QIndex(j) + i] = v.q[j + 1](i);
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < kNumJoints; ++i) x[UIndex(j) + i] = v.u[j](i);
  }
  x[TIndex()] = v.duration_s;
  return x;
}

GaitVariables GaitNlp::Unpack(const double* x) const {
  const int n = num_intervals_;
  GaitVariables v;
  for (int j = -1; j <= n; ++j) v.q.push_back(Eigen::Map<const Vec5<double>>(x + QIndex(j)));
  for (int j = 0; j < n; ++j) v.u.push_back(Eigen::Map<const Vec5<double>>(x + UIndex(j)));
  v.duration_s = x[TIndex()];
  return v;
}

double GaitNlp::Objective(const double* x) const {
  double f = 0.0;
  for (const Entry& e : cost_) {
    double y = 0.0;
    e.block->Values(Gather(e, x).data(), &y);
    f += y;
  }
  return f;
}

void GaitNlp::Constraints(const double* x, double* g) const {
  for (const Entry& e : constraints_) {
    e.block->Values(Gather(e, x).data(), g + e.first_row);
    for (int r = 0; r < e.block->num_rows(); ++r) g[e.first_row + r] *= e.scale;
  }
}

double GaitNlp::FamilyViolation(const std::vector<double>& g, int family) const {
  double worst = 0.0;
  for (const Entry& e : constraints_) {
    if (e.family != family) continue;
    for (int r = e.first_row; r < e.first_row + e.block->num_rows(); ++r) {
      worst = std::max({worst, (g_lower_[r] - g[r]) / e.scale, (g[r] - g_upper_[r]) / e.scale});
    }
  }
  return worst;
}

bool GaitNlp::get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                           IndexStyleEnum& index_style) {
  n = num_variables();
  m = num_constraints();
  nnz_jac_g = static_cast<Index>(jacobian_rows_.size());
  nnz_h_lag = static_cast<Index>(hessian_rows_.size());
  index_style = C_STYLE;
  return true;
}

bool GaitNlp::get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                              Number* g_u) {
  CHECK_EQ(n, num_variables());
  CHECK_EQ(m, num_constraints());
  std::copy(x_lower_.begin(), x_lower_.end(), x_l);
  std::copy(x_upper_.begin(), x_upper_.end(), x_u);
  std::copy(g_lower_.begin(), g_lower_.end(), g_l);
  std::copy(g_upper_.begin(), g_upper_.end(), g_u);
  return true;
}

bool GaitNlp::get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*,
                                 Number*, Index, bool init_lambda, Number*) {
  // IPOPT asks for multipliers only with warm_start_init_point, not set here.
  CHECK(init_x && !init_z && !init_lambda);
  CHECK_EQ(n, num_variables());
  std::copy(start_.begin(), start_.end(), x);
  return true;
}

bool GaitNlp::eval_f(Index, const Number* x, bool, Number& obj_value) {
  const auto start = Clock::now();
  obj_value = Objective(x);
  evaluation_time_s_ += SecondsSince(start);
  return std::isfinite(obj_value);
}

bool GaitNlp::eval_grad_f(Index n, const Number* x, bool, Number* grad_f) {
  const auto start = Clock::now();
  std::fill(grad_f, grad_f + n, 0.0);
  const double one = 1.0;
  for (const Entry& e : cost_) {
    std::vector<double> gradient(e.block->num_columns());
    e.block->WeightedGradient(Gather(e, x).data(), &one, gradient.data());
    for (int a = 0; a < e.block->num_columns(); ++a) grad_f[e.block->columns()[a]] += gradient[a];
  }
  evaluation_time_s_ += SecondsSince(start);
  return true;
}

bool GaitNlp::eval_g(Index, const Number* x, bool, Index, Number* g) {
  const auto start = Clock::now();
  Constraints(x, g);
  evaluation_time_s_ += SecondsSince(start);
  return true;
}

bool GaitNlp::eval_jac_g(Index, const Number* x, bool, Index, Index nele_jac, Index* iRow,
                         Index* jCol, Number* values) {
  CHECK_EQ(nele_jac, static_cast<Index>(jacobian_rows_.size()));
  if (values == nullptr) {
    std::copy(jacobian_rows_.begin(), jacobian_rows_.end(), iRow);
    std::copy(jacobian_cols_.begin(), jacobian_cols_.end(), jCol);
    return true;
  }
  const auto start = Clock::now();
  std::fill(values, values + nele_jac, 0.0);
  for (const Entry& e : constraints_) {
    const int rows = e.block->num_rows();
    const int k = e.block->num_columns();
    std::vector<double> y(rows), jacobian(rows * k);
    e.block->Jacobian(Gather(e, x).data(), y.data(), jacobian.data());
    for (int i = 0; i < rows * k; ++i) values[e.jacobian_index[i]] += e.scale * jacobian[i];
  }
  evaluation_time_s_ += SecondsSince(start);
  return true;
}

bool GaitNlp::eval_h(Index, const Number* x, bool, Number obj_factor, Index,
                     const Number* lambda, bool, Index nele_hess, Index* iRow, Index* jCol,
                     Number* values) {
  CHECK(hessian_ == IpoptHessian::kDifferencedJets) << "IPOPT asked L-BFGS for a Hessian";
  CHECK_EQ(nele_hess, static_cast<Index>(hessian_rows_.size()));
  if (values == nullptr) {
    std::copy(hessian_rows_.begin(), hessian_rows_.end(), iRow);
    std::copy(hessian_cols_.begin(), hessian_cols_.end(), jCol);
    return true;
  }
  const auto start = Clock::now();
  std::fill(values, values + nele_hess, 0.0);
  auto add = [&](const Entry& e, const double* weights) {
    const int k = e.block->num_columns();
    std::vector<double> hessian(k * k);
    e.block->WeightedHessian(Gather(e, x).data(), weights, e.vary, hessian.data());
    for (int i = 0; i < k * k; ++i) {
      if (e.hessian_index[i] >= 0) values[e.hessian_index[i]] += hessian[i];
    }
  };
  if (obj_factor != 0.0) {
    for (const Entry& e : cost_) add(e, &obj_factor);
  }
  for (const Entry& e : constraints_) {
    std::vector<double> weights(lambda + e.first_row, lambda + e.first_row + e.block->num_rows());
    bool any = false;
    for (double& w : weights) {
      w *= e.scale;
      any |= w != 0.0;
    }
    if (any) add(e, weights.data());
  }
  const double seconds = SecondsSince(start);
  evaluation_time_s_ += seconds;
  hessian_time_s_ += seconds;
  return true;
}

void GaitNlp::finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                                const Number*, Index, const Number*, const Number*, Number,
                                const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  final_x_.assign(x, x + n);
}

const char* StatusName(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "unknown";
}

void SetIpoptOptions(const IpoptGaitSettings& s, double constraint_violation_tolerance,
                     Ipopt::OptionsList* o) {
  o->SetStringValue("sb", "yes");  // no banner
  o->SetIntegerValue("print_level", s.print_level);
  o->SetStringValue("linear_solver", "mumps");  // the only one Debian's IPOPT has
  o->SetStringValue("mu_strategy", s.mu_strategy);
  o->SetNumericValue("tol", s.tol);
  o->SetNumericValue("constr_viol_tol", constraint_violation_tolerance);
  // An "acceptable" stop must still meet our feasibility (IPOPT's default
  // would accept 1e-2).
  o->SetNumericValue("acceptable_constr_viol_tol", constraint_violation_tolerance);
  o->SetNumericValue("bound_relax_factor", s.bound_relax_factor);
  o->SetIntegerValue("max_iter", s.max_iterations);
  if (s.hessian == IpoptHessian::kLimitedMemory) {
    o->SetStringValue("hessian_approximation", "limited-memory");
    o->SetIntegerValue("limited_memory_max_history", s.lbfgs_memory);
  } else {
    o->SetStringValue("hessian_approximation", "exact");
  }
  o->SetStringValue("derivative_test", s.derivative_test);
}

}  // namespace

IpoptGaitResult SolveGaitWithIpopt(const BipedModel& model, const IpoptGaitSettings& settings,
                                   GaitProblem* problem) {
  IpoptGaitResult result;
  const Ipopt::SmartPtr<GaitNlp> nlp = new GaitNlp(model, *problem, settings.hessian);
  result.num_variables = nlp->num_variables();
  result.num_constraints = nlp->num_constraints();
  const Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->RethrowNonIpoptException(true);
  SetIpoptOptions(settings, nlp->constraint_violation_tolerance(), GetRawPtr(app->Options()));
  // From a stream, not the default ipopt.opt of the working directory: the
  // settings are all here.
  std::istringstream no_option_file;
  const Ipopt::ApplicationReturnStatus init = app->Initialize(no_option_file);
  CHECK_EQ(init, Ipopt::Solve_Succeeded) << "IPOPT did not initialize: " << StatusName(init);

  const auto start = Clock::now();
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
  result.wall_time_s = SecondsSince(start);
  result.status = StatusName(status);
  result.solved = status == Ipopt::Solve_Succeeded;
  if (IsValid(app->Statistics())) result.iterations = app->Statistics()->IterationCount();
  result.evaluation_time_s = nlp->evaluation_time_s();
  result.hessian_time_s = nlp->hessian_time_s();
  if (!nlp->final_x().empty()) problem->SetVariables(nlp->Unpack(nlp->final_x().data()));
  return result;
}

GaitNlpEvaluation EvaluateGaitNlp(const BipedModel& model, const GaitProblem& problem) {
  const GaitNlp nlp(model, problem, IpoptHessian::kDifferencedJets);
  const std::vector<double>& x = nlp.start();
  std::vector<double> g(nlp.num_constraints());
  nlp.Constraints(x.data(), g.data());
  GaitNlpEvaluation e;
  e.objective = nlp.Objective(x.data());
  e.dynamics_nm = nlp.FamilyViolation(g, kDynamics);
  e.periodicity = nlp.FamilyViolation(g, kPeriodicity);
  e.joint_rate_radps = nlp.FamilyViolation(g, kJointRate);
  e.foot_height_m = nlp.FamilyViolation(g, kFootHeight);
  return e;
}

}  // namespace biped
