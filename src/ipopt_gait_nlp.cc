#include "biped/ipopt_gait_nlp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <utility>
#include <vector>

#include "IpIpoptApplication.hpp"
#include "IpSolveStatistics.hpp"
#include "IpTNLP.hpp"
#include "gait_transcription.h"
#include "glog/logging.h"
#include "hessian_jet.h"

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

// A few rows of the NLP (or one term of the objective) that read a few
// entries ("columns") of x: one block of the transcription.
class NlpBlock {
 public:
  // Rows: the function's residuals from first_row on.
  NlpBlock(std::shared_ptr<ceres::CostFunction> function, std::vector<int> columns,
           int first_row = 0)
      : function_(std::move(function)), columns_(std::move(columns)),
        constant_slope_(columns_.size(), false), first_row_(first_row) {
    int size = 0;
    for (const int32_t s : function_->parameter_block_sizes()) size += s;
    CHECK_EQ(size, num_columns());
  }
  virtual ~NlpBlock() = default;

  const std::vector<int>& columns() const { return columns_; }
  int num_columns() const { return static_cast<int>(columns_.size()); }
  virtual int num_rows() const { return function_->num_residuals() - first_row_; }

  // The rows enter affinely with a constant slope in these local columns, so
  // they add nothing to the Hessian (the dynamics in u(j)).
  void SetConstantSlope(int first, int count) {
    for (int a = first; a < first + count; ++a) constant_slope_[a] = true;
  }
  bool constant_slope(int a) const { return constant_slope_[a]; }

  // y = rows(x), x the block's columns.
  virtual void Values(const double* x, double* y) const {
    std::vector<double> all(function_rows());
    FunctionValues(x, all.data());
    std::copy(all.begin() + first_row_, all.end(), y);
  }
  // y and dy/dx (autodiff), row-major num_rows x num_columns.
  virtual void Jacobian(const double* x, double* y, double* jacobian) const {
    const int k = num_columns();
    std::vector<double> all(function_rows()), all_jacobian(function_rows() * k);
    FunctionJacobian(x, all.data(), all_jacobian.data());
    std::copy(all.begin() + first_row_, all.end(), y);
    std::copy(all_jacobian.begin() + first_row_ * k, all_jacobian.end(), jacobian);
  }

  // d/dx sum_r w_r y_r(x).
  void WeightedGradient(const double* x, const double* w, double* gradient) const {
    const int k = num_columns();
    std::vector<double> y(num_rows()), jacobian(num_rows() * k);
    Jacobian(x, y.data(), jacobian.data());
    std::fill(gradient, gradient + k, 0.0);
    for (int r = 0; r < num_rows(); ++r) {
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

 protected:
  void FunctionValues(const double* x, double* y) const {
    CHECK(function_->Evaluate(Blocks(x).data(), y, nullptr));
  }
  // The function's residuals and their Jacobian, row-major over the columns.
  void FunctionJacobian(const double* x, double* y, double* jacobian) const {
    const std::vector<int32_t>& sizes = function_->parameter_block_sizes();
    const int rows = function_->num_residuals();
    const int k = num_columns();
    std::vector<std::vector<double>> blocks(sizes.size());
    std::vector<double*> pointers;
    for (size_t b = 0; b < sizes.size(); ++b) {
      blocks[b].resize(rows * sizes[b]);
      pointers.push_back(blocks[b].data());
    }
    CHECK(function_->Evaluate(Blocks(x).data(), y, pointers.data()));
    int offset = 0;
    for (size_t b = 0; b < sizes.size(); ++b) {
      for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < sizes[b]; ++c) jacobian[r * k + offset + c] = blocks[b][r * sizes[b] + c];
      }
      offset += sizes[b];
    }
  }
  int function_rows() const { return function_->num_residuals(); }

 private:
  // Pointers to the parameter blocks inside the block's columns.
  std::vector<const double*> Blocks(const double* x) const {
    std::vector<const double*> pointers;
    int offset = 0;
    for (const int32_t s : function_->parameter_block_sizes()) {
      pointers.push_back(x + offset);
      offset += s;
    }
    return pointers;
  }

  std::shared_ptr<ceres::CostFunction> function_;
  std::vector<int> columns_;
  std::vector<bool> constant_slope_;
  int first_row_;
};

// One term of the objective: the sum of squares of a cost block's residuals,
// J1 = sum r^T r (as GaitProblem::CostJ1()).
class SumOfSquaresBlock final : public NlpBlock {
 public:
  using NlpBlock::NlpBlock;
  int num_rows() const override { return 1; }
  void Values(const double* x, double* y) const override {
    std::vector<double> r(function_rows());
    FunctionValues(x, r.data());
    y[0] = 0.0;
    for (const double ri : r) y[0] += ri * ri;
  }
  void Jacobian(const double* x, double* y, double* jacobian) const override {
    const int k = num_columns();
    std::vector<double> r(function_rows()), dr(function_rows() * k);
    FunctionJacobian(x, r.data(), dr.data());
    y[0] = 0.0;
    std::fill(jacobian, jacobian + k, 0.0);
    for (int i = 0; i < function_rows(); ++i) {
      y[0] += r[i] * r[i];
      for (int a = 0; a < k; ++a) jacobian[a] += 2.0 * r[i] * dr[i * k + a];
    }
  }
};

// The NLP of ipopt_gait_nlp.h: the transcription's constraint blocks as rows,
// in its order.
class GaitNlp : public Ipopt::TNLP {
 public:
  // second_order false: as if no block had exact second derivatives.
  GaitNlp(const BipedModel& model, const GaitProblem& problem, IpoptHessian hessian,
          bool second_order = true);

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
  // grad f (n entries) and IPOPT's Jacobian values.
  void ObjectiveGradient(const double* x, double* grad_f) const;
  void ConstraintJacobian(const double* x, double* values) const;
  // IPOPT's Hessian values (the lower triangle of hessian_rows(),
  // hessian_cols()) of obj_factor f + lambda^T g by the NLP's option.
  void LagrangianHessian(const double* x, double obj_factor, const double* lambda,
                         double* values) const;
  const std::vector<int>& jacobian_rows() const { return jacobian_rows_; }
  const std::vector<int>& jacobian_cols() const { return jacobian_cols_; }
  const std::vector<int>& hessian_rows() const { return hessian_rows_; }
  const std::vector<int>& hessian_cols() const { return hessian_cols_; }
  bool fixed(int k) const { return x_lower_[k] == x_upper_[k]; }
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
    // Exact second derivatives (hessian_jet.h), null if the block has none
    // or differentiates along more columns than it can: then differenced.
    std::shared_ptr<const SecondOrderFunction> second_order;
    int first_value = 0;  // the rows are the function's values from this one on
    std::vector<int> active;  // the local columns that vary
    // [PackedIndex(a, b)] over `active` -> entry of IPOPT's Hessian, and the
    // factor of the local entry there (2 when a != b read the same column).
    std::vector<int> packed_index;
    std::vector<double> packed_factor;
  };
  // Adds the Hessian of sum_r w_r rows_r (of the objective term's sum of
  // squares with w_0) at x into IPOPT's values.
  void AddHessian(const Entry& e, const double* x, const double* weights, double* values) const;
  void AddExactHessian(const Entry& e, const std::vector<double>& local, const double* weights,
                       double* values) const;

  int QIndex(int j) const { return kNumJoints * (j + 1); }  // j = -1..N
  int UIndex(int j) const { return kNumJoints * (num_intervals_ + 2 + j); }
  int TIndex() const { return kNumJoints * (2 * num_intervals_ + 2); }
  // The columns of the variables, in order.
  std::vector<int> Columns(const std::vector<GaitVariable>& variables) const;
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

GaitNlp::GaitNlp(const BipedModel& model, const GaitProblem& problem, IpoptHessian hessian,
                 bool second_order)
    : num_intervals_(problem.options().num_intervals), hessian_(hessian) {
  const GaitProblemOptions& o = problem.options();
  const int n = num_intervals_;
  constraint_violation_tolerance_ = std::min(
      {o.dynamics_tolerance_nm, o.periodicity_tolerance, o.inequality_tolerance});
  const GaitTranscription transcription = TranscribeGaitProblem(model, o);

  // Variables and their bounds.  q(0), q(N) (eq. 20-21) and single-valued
  // torques (u1) get equal bounds: IPOPT makes them parameters.
  start_ = Pack(problem.Variables());
  x_lower_.assign(start_.size(), -kNoBound);
  x_upper_.assign(start_.size(), kNoBound);
  for (const int j : {0, n}) {
    for (int i = 0; i < kNumJoints; ++i) {
      const int k = QIndex(j) + i;
      x_lower_[k] = x_upper_[k] = start_[k];
    }
  }
  for (const VariableBounds& box : transcription.bounds) {
    const std::vector<int> columns = Columns({box.variable});
    for (size_t a = 0; a < columns.size(); ++a) {
      x_lower_[columns[a]] = box.lower[a];
      x_upper_[columns[a]] = box.upper[a];
    }
  }

  // Objective, eq. 15-16: one term per cost block.
  for (const CostBlock& cost : transcription.costs) {
    Entry e;
    e.block = std::make_unique<SumOfSquaresBlock>(cost.cost, Columns(cost.variables));
    if (second_order) e.second_order = cost.second_order;
    cost_.push_back(std::move(e));
  }
  // Constraints: one row per value with the block's bounds, scaled by the
  // family's tolerance; a box on a variable itself (the q box) becomes that
  // variable's bounds.
  for (const ConstraintBlock& c : transcription.constraints) {
    const std::vector<int> columns = Columns(c.variables);
    if (c.bounds_a_variable) {
      for (size_t a = 0; a < columns.size(); ++a) {
        x_lower_[columns[a]] = std::max(x_lower_[columns[a]], c.lower[a]);
        x_upper_[columns[a]] = std::min(x_upper_[columns[a]], c.upper[a]);
      }
      continue;
    }
    auto block = std::make_unique<NlpBlock>(c.values, columns, c.leading_constant_values);
    int offset = 0;
    for (size_t b = 0; b < c.variables.size(); ++b) {
      const bool affine = std::find(c.affine_parameters.begin(), c.affine_parameters.end(),
                                    static_cast<int>(b)) != c.affine_parameters.end();
      if (affine) block->SetConstantSlope(offset, c.variables[b].size());
      offset += c.variables[b].size();
    }
    const int first = c.leading_constant_values;
    AddConstraint(std::move(block), c.family, c.lower.data() + first, c.upper.data() + first,
                  FamilyTolerance(o, c.family));
    if (second_order) constraints_.back().second_order = c.second_order;
    constraints_.back().first_value = first;
  }
  BuildStructure();
}

std::vector<int> GaitNlp::Columns(const std::vector<GaitVariable>& variables) const {
  std::vector<int> columns;
  for (const GaitVariable& v : variables) {
    int start = TIndex();
    if (v.kind == GaitVariable::Kind::kJointAngles) start = QIndex(v.node);
    if (v.kind == GaitVariable::Kind::kTorques) start = UIndex(v.node);
    for (int i = 0; i < v.size(); ++i) columns.push_back(start + i);
  }
  return columns;
}

void GaitNlp::AddConstraint(std::unique_ptr<NlpBlock> block, int family, const double* lower,
                            const double* upper, double tolerance) {
  Entry e;
  e.family = family;
  e.first_row = num_constraints();
  e.scale = constraint_violation_tolerance_ / tolerance;
  auto scaled = [&](double bound) {
    return std::isfinite(bound) ? e.scale * bound : std::copysign(kNoBound, bound);
  };
  for (int r = 0; r < block->num_rows(); ++r) {
    g_lower_.push_back(scaled(lower[r]));
    g_upper_.push_back(scaled(upper[r]));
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
    for (int a = 0; a < k; ++a) {
      if (e->vary[a]) e->active.push_back(a);
    }
    if (e->second_order != nullptr &&
        static_cast<int>(e->active.size()) > e->second_order->max_active()) {
      e->second_order = nullptr;
    }
    for (size_t a = 0; a < e->active.size(); ++a) {
      for (size_t b = 0; b <= a; ++b) {
        const int ca = cols[e->active[a]], cb = cols[e->active[b]];
        e->packed_index.push_back(index(&hessian, std::max(ca, cb), std::min(ca, cb)));
        e->packed_factor.push_back(a != b && ca == cb ? 2.0 : 1.0);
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

void GaitNlp::ObjectiveGradient(const double* x, double* grad_f) const {
  std::fill(grad_f, grad_f + num_variables(), 0.0);
  const double one = 1.0;
  for (const Entry& e : cost_) {
    std::vector<double> gradient(e.block->num_columns());
    e.block->WeightedGradient(Gather(e, x).data(), &one, gradient.data());
    for (int a = 0; a < e.block->num_columns(); ++a) grad_f[e.block->columns()[a]] += gradient[a];
  }
}

bool GaitNlp::eval_grad_f(Index, const Number* x, bool, Number* grad_f) {
  const auto start = Clock::now();
  ObjectiveGradient(x, grad_f);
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
  ConstraintJacobian(x, values);
  evaluation_time_s_ += SecondsSince(start);
  return true;
}

void GaitNlp::ConstraintJacobian(const double* x, double* values) const {
  std::fill(values, values + jacobian_rows_.size(), 0.0);
  for (const Entry& e : constraints_) {
    const int rows = e.block->num_rows();
    const int k = e.block->num_columns();
    std::vector<double> y(rows), jacobian(rows * k);
    e.block->Jacobian(Gather(e, x).data(), y.data(), jacobian.data());
    for (int i = 0; i < rows * k; ++i) values[e.jacobian_index[i]] += e.scale * jacobian[i];
  }
}

void GaitNlp::AddExactHessian(const Entry& e, const std::vector<double>& local,
                              const double* weights, double* values) const {
  const SecondOrderFunction& f = *e.second_order;
  const int n = static_cast<int>(e.active.size());
  const int m = PackedSize(n);
  const int num_values = f.num_values();
  std::vector<double> y(num_values), gradients(num_values * n), hessians(num_values * m);
  f.Evaluate(local.data(), e.active, y.data(), gradients.data(), hessians.data());
  std::vector<double> sum(m, 0.0);
  if (e.family < 0) {
    // w_0 sum_v y_v^2: 2 w_0 sum_v (grad y_v grad y_v^T + y_v hess y_v).
    const double w = 2.0 * weights[0];
    for (int v = 0; v < num_values; ++v) {
      const double* g = gradients.data() + v * n;
      const double* h = hessians.data() + v * m;
      int k = 0;
      for (int a = 0; a < n; ++a) {
        for (int b = 0; b <= a; ++b, ++k) sum[k] += w * (g[a] * g[b] + y[v] * h[k]);
      }
    }
  } else {
    for (int r = 0; r < e.block->num_rows(); ++r) {
      if (weights[r] == 0.0) continue;
      const double* h = hessians.data() + (e.first_value + r) * m;
      for (int k = 0; k < m; ++k) sum[k] += weights[r] * h[k];
    }
  }
  for (int k = 0; k < m; ++k) values[e.packed_index[k]] += e.packed_factor[k] * sum[k];
}

void GaitNlp::AddHessian(const Entry& e, const double* x, const double* weights,
                         double* values) const {
  const std::vector<double> local = Gather(e, x);
  if (hessian_ == IpoptHessian::kExact && e.second_order != nullptr) {
    AddExactHessian(e, local, weights, values);
    return;
  }
  const int k = e.block->num_columns();
  std::vector<double> hessian(k * k);
  e.block->WeightedHessian(local.data(), weights, e.vary, hessian.data());
  for (int i = 0; i < k * k; ++i) {
    if (e.hessian_index[i] >= 0) values[e.hessian_index[i]] += hessian[i];
  }
}

void GaitNlp::LagrangianHessian(const double* x, double obj_factor, const double* lambda,
                                double* values) const {
  std::fill(values, values + hessian_rows_.size(), 0.0);
  if (obj_factor != 0.0) {
    for (const Entry& e : cost_) AddHessian(e, x, &obj_factor, values);
  }
  for (const Entry& e : constraints_) {
    std::vector<double> weights(lambda + e.first_row, lambda + e.first_row + e.block->num_rows());
    bool any = false;
    for (double& w : weights) {
      w *= e.scale;
      any |= w != 0.0;
    }
    if (any) AddHessian(e, x, weights.data(), values);
  }
}

bool GaitNlp::eval_h(Index, const Number* x, bool, Number obj_factor, Index,
                     const Number* lambda, bool, Index nele_hess, Index* iRow, Index* jCol,
                     Number* values) {
  CHECK(hessian_ != IpoptHessian::kLimitedMemory) << "IPOPT asked L-BFGS for a Hessian";
  CHECK_EQ(nele_hess, static_cast<Index>(hessian_rows_.size()));
  if (values == nullptr) {
    std::copy(hessian_rows_.begin(), hessian_rows_.end(), iRow);
    std::copy(hessian_cols_.begin(), hessian_cols_.end(), jCol);
    return true;
  }
  const auto start = Clock::now();
  LagrangianHessian(x, obj_factor, lambda, values);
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
  // IPOPT prints its timing statistics at its J_SUMMARY level (3) and above.
  constexpr int kSummaryLevel = 3;
  o->SetIntegerValue("print_level", s.print_timing_statistics
                                        ? std::max(s.print_level, kSummaryLevel)
                                        : s.print_level);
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
  o->SetStringValue("print_timing_statistics", s.print_timing_statistics ? "yes" : "no");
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

struct GaitNlpDerivatives::Nlps {
  Ipopt::SmartPtr<GaitNlp> exact, differenced;
};

GaitNlpDerivatives::GaitNlpDerivatives(const BipedModel& model, const GaitProblem& problem,
                                       bool second_order)
    : nlps_(new Nlps{new GaitNlp(model, problem, IpoptHessian::kExact, second_order),
                     new GaitNlp(model, problem, IpoptHessian::kDifferencedJets)}) {}

GaitNlpDerivatives::~GaitNlpDerivatives() = default;

int GaitNlpDerivatives::num_variables() const { return nlps_->exact->num_variables(); }
int GaitNlpDerivatives::num_constraints() const { return nlps_->exact->num_constraints(); }
const std::vector<double>& GaitNlpDerivatives::start() const { return nlps_->exact->start(); }
bool GaitNlpDerivatives::fixed(int k) const { return nlps_->exact->fixed(k); }

std::vector<double> GaitNlpDerivatives::LagrangianGradient(const std::vector<double>& x,
                                                           double obj_factor,
                                                           const std::vector<double>& lambda) const {
  const GaitNlp& nlp = *nlps_->exact;
  CHECK_EQ(static_cast<int>(x.size()), nlp.num_variables());
  CHECK_EQ(static_cast<int>(lambda.size()), nlp.num_constraints());
  std::vector<double> gradient(x.size());
  nlp.ObjectiveGradient(x.data(), gradient.data());
  for (double& g : gradient) g *= obj_factor;
  std::vector<double> jacobian(nlp.jacobian_rows().size());
  nlp.ConstraintJacobian(x.data(), jacobian.data());
  for (size_t i = 0; i < jacobian.size(); ++i) {
    gradient[nlp.jacobian_cols()[i]] += lambda[nlp.jacobian_rows()[i]] * jacobian[i];
  }
  return gradient;
}

std::vector<double> GaitNlpDerivatives::LagrangianHessian(IpoptHessian hessian,
                                                          const std::vector<double>& x,
                                                          double obj_factor,
                                                          const std::vector<double>& lambda) const {
  CHECK(hessian != IpoptHessian::kLimitedMemory);
  const GaitNlp& nlp = hessian == IpoptHessian::kExact ? *nlps_->exact : *nlps_->differenced;
  CHECK_EQ(static_cast<int>(x.size()), nlp.num_variables());
  CHECK_EQ(static_cast<int>(lambda.size()), nlp.num_constraints());
  std::vector<double> values(nlp.hessian_rows().size());
  nlp.LagrangianHessian(x.data(), obj_factor, lambda.data(), values.data());
  const int n = nlp.num_variables();
  std::vector<double> dense(static_cast<size_t>(n) * n, 0.0);
  for (size_t i = 0; i < values.size(); ++i) {
    const int r = nlp.hessian_rows()[i], c = nlp.hessian_cols()[i];
    if (nlp.fixed(r) || nlp.fixed(c)) continue;
    dense[static_cast<size_t>(r) * n + c] = values[i];
    dense[static_cast<size_t>(c) * n + r] = values[i];
  }
  return dense;
}

}  // namespace biped
