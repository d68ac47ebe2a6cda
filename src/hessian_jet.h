// Exact second derivatives of the templated functors of residuals/ by
// second-order forward-mode automatic differentiation.  Private to the
// library (the IPOPT comparison's exact Hessian of the Lagrangian).
//
// HessianJet<K> carries a value a, its gradient g and its Hessian H over n
// seeded variables (n <= K, the same n for every non-constant scalar of one
// evaluation; n = 0 marks a constant), and propagates them by the chain rule:
//
//   f(x)       ->  (f(a), f'(a) g, f'(a) H + f''(a) g g^T)
//   x * y      ->  (a b, a g_y + b g_x, a H_y + b H_x + g_x g_y^T + g_y g_x^T)
//
// H is stored as its lower triangle row by row, entry (i, j <= i) at
// i (i + 1) / 2 + j, so that the first n variables' triangle is the first
// n (n + 1) / 2 entries: a functor's K parameters with only n of them seeded
// (the others held constant, e.g. the fixed q(0), q(N)) cost n^2 / 2 per
// operation, not K^2 / 2.  Ceres' Jet cannot be nested for this (its
// Jet-scalar operators do not deduce for Jet<Jet<double, N>, M> with double
// constants, which the model's templated code is full of).
//
// SecondOrderFunction is the type-erased evaluator of one functor's values,
// gradients and Hessians (MakeSecondOrder).
#ifndef BIPED_SRC_HESSIAN_JET_H_
#define BIPED_SRC_HESSIAN_JET_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "glog/logging.h"

namespace biped {

// Entries of a packed lower triangle of n x n.
constexpr int PackedSize(int n) { return n * (n + 1) / 2; }
constexpr int PackedIndex(int i, int j) { return i * (i + 1) / 2 + j; }  // j <= i

template <int K>
class HessianJet {
 public:
  // User-provided, so that value-initialization (std::vector<HessianJet>(k),
  // T()) does not zero the arrays: only the first n entries are ever read.
  HessianJet() {}
  explicit HessianJet(double value) : a(value) {}
  // The variable `index` of n, at value.
  static HessianJet Variable(double value, int index, int n) {
    HessianJet x(value);
    x.n = n;
    std::fill(x.g.begin(), x.g.begin() + n, 0.0);
    std::fill(x.h.begin(), x.h.begin() + PackedSize(n), 0.0);
    x.g[index] = 1.0;
    return x;
  }

  // Copies only the seeded part (K may be far above n).
  HessianJet(const HessianJet& o) : a(o.a), n(o.n) { CopyDerivatives(o); }
  HessianJet& operator=(const HessianJet& o) {
    a = o.a;
    n = o.n;
    CopyDerivatives(o);
    return *this;
  }

  bool constant() const { return n == 0; }
  double gradient(int i) const { return constant() ? 0.0 : g[i]; }
  double hessian(int packed) const { return constant() ? 0.0 : h[packed]; }

  HessianJet& operator+=(const HessianJet& y) { return *this = *this + y; }
  HessianJet& operator-=(const HessianJet& y) { return *this = *this - y; }
  HessianJet& operator*=(const HessianJet& y) { return *this = *this * y; }
  HessianJet& operator/=(const HessianJet& y) { return *this = *this / y; }
  HessianJet& operator+=(double s) {
    a += s;
    return *this;
  }
  HessianJet& operator-=(double s) {
    a -= s;
    return *this;
  }
  HessianJet& operator*=(double s) { return *this = *this * s; }
  HessianJet& operator/=(double s) { return *this = *this * (1.0 / s); }

  // The chain rule for a scalar function with f(a) = f0, f'(a) = f1,
  // f''(a) = f2.
  HessianJet Chain(double f0, double f1, double f2) const {
    HessianJet r(f0);
    r.n = n;
    for (int i = 0; i < n; ++i) r.g[i] = f1 * g[i];
    int k = 0;
    for (int i = 0; i < n; ++i) {
      const double gi = f2 * g[i];
      for (int j = 0; j <= i; ++j, ++k) r.h[k] = f1 * h[k] + gi * g[j];
    }
    return r;
  }

  // s x + t y for a non-constant x (and y, when both are).
  static HessianJet Combine(double s, const HessianJet& x, double t, const HessianJet& y) {
    HessianJet r(s * x.a + t * y.a);
    const HessianJet& d = x.constant() ? y : x;
    r.n = d.n;
    if (r.n == 0) return r;
    const int m = PackedSize(r.n);
    if (x.constant() || y.constant()) {
      const double w = x.constant() ? t : s;
      for (int i = 0; i < r.n; ++i) r.g[i] = w * d.g[i];
      for (int k = 0; k < m; ++k) r.h[k] = w * d.h[k];
      return r;
    }
    CHECK_EQ(x.n, y.n);
    for (int i = 0; i < r.n; ++i) r.g[i] = s * x.g[i] + t * y.g[i];
    for (int k = 0; k < m; ++k) r.h[k] = s * x.h[k] + t * y.h[k];
    return r;
  }

  friend HessianJet operator+(const HessianJet& x, const HessianJet& y) {
    return Combine(1.0, x, 1.0, y);
  }
  friend HessianJet operator-(const HessianJet& x, const HessianJet& y) {
    return Combine(1.0, x, -1.0, y);
  }
  friend HessianJet operator-(const HessianJet& x) { return x * -1.0; }
  friend HessianJet operator+(const HessianJet& x) { return x; }
  friend HessianJet operator+(const HessianJet& x, double s) {
    HessianJet r = x;
    r.a += s;
    return r;
  }
  friend HessianJet operator+(double s, const HessianJet& x) { return x + s; }
  friend HessianJet operator-(const HessianJet& x, double s) { return x + (-s); }
  friend HessianJet operator-(double s, const HessianJet& x) { return (-x) + s; }
  friend HessianJet operator*(const HessianJet& x, double s) {
    HessianJet r(x.a * s);
    r.n = x.n;
    for (int i = 0; i < x.n; ++i) r.g[i] = s * x.g[i];
    const int m = PackedSize(x.n);
    for (int k = 0; k < m; ++k) r.h[k] = s * x.h[k];
    return r;
  }
  friend HessianJet operator*(double s, const HessianJet& x) { return x * s; }
  friend HessianJet operator/(const HessianJet& x, double s) { return x * (1.0 / s); }
  friend HessianJet operator/(double s, const HessianJet& x) {
    const double inv = 1.0 / x.a;
    return x.Chain(s * inv, -s * inv * inv, 2.0 * s * inv * inv * inv);
  }

  friend HessianJet operator*(const HessianJet& x, const HessianJet& y) {
    if (x.constant()) return y * x.a;
    if (y.constant()) return x * y.a;
    CHECK_EQ(x.n, y.n);
    HessianJet r(x.a * y.a);
    const int n = x.n;
    r.n = n;
    for (int i = 0; i < n; ++i) r.g[i] = x.a * y.g[i] + y.a * x.g[i];
    int k = 0;
    for (int i = 0; i < n; ++i) {
      const double xi = x.g[i], yi = y.g[i];
      for (int j = 0; j <= i; ++j, ++k) {
        r.h[k] = x.a * y.h[k] + y.a * x.h[k] + xi * y.g[j] + yi * x.g[j];
      }
    }
    return r;
  }
  friend HessianJet operator/(const HessianJet& x, const HessianJet& y) {
    if (y.constant()) return x * (1.0 / y.a);
    return x * (1.0 / y);
  }

#define BIPED_HESSIAN_JET_COMPARE(op)                                                      \
  friend bool operator op(const HessianJet& x, const HessianJet& y) { return x.a op y.a; } \
  friend bool operator op(const HessianJet& x, double s) { return x.a op s; }             \
  friend bool operator op(double s, const HessianJet& x) { return s op x.a; }
  BIPED_HESSIAN_JET_COMPARE(<)
  BIPED_HESSIAN_JET_COMPARE(<=)
  BIPED_HESSIAN_JET_COMPARE(>)
  BIPED_HESSIAN_JET_COMPARE(>=)
  BIPED_HESSIAN_JET_COMPARE(==)
  BIPED_HESSIAN_JET_COMPARE(!=)
#undef BIPED_HESSIAN_JET_COMPARE

  friend HessianJet sin(const HessianJet& x) {
    const double s = std::sin(x.a), c = std::cos(x.a);
    return x.Chain(s, c, -s);
  }
  friend HessianJet cos(const HessianJet& x) {
    const double s = std::sin(x.a), c = std::cos(x.a);
    return x.Chain(c, -s, -c);
  }
  friend HessianJet tan(const HessianJet& x) {
    const double t = std::tan(x.a), d = 1.0 + t * t;
    return x.Chain(t, d, 2.0 * t * d);
  }
  friend HessianJet exp(const HessianJet& x) {
    const double e = std::exp(x.a);
    return x.Chain(e, e, e);
  }
  friend HessianJet log(const HessianJet& x) {
    const double inv = 1.0 / x.a;
    return x.Chain(std::log(x.a), inv, -inv * inv);
  }
  friend HessianJet sqrt(const HessianJet& x) {
    const double s = std::sqrt(x.a);
    return x.Chain(s, 0.5 / s, -0.25 / (s * x.a));
  }
  friend HessianJet pow(const HessianJet& x, double p) {
    return x.Chain(std::pow(x.a, p), p * std::pow(x.a, p - 1.0),
                   p * (p - 1.0) * std::pow(x.a, p - 2.0));
  }
  friend HessianJet asin(const HessianJet& x) {
    const double d = 1.0 - x.a * x.a, s = std::sqrt(d);
    return x.Chain(std::asin(x.a), 1.0 / s, x.a / (d * s));
  }
  friend HessianJet acos(const HessianJet& x) {
    const double d = 1.0 - x.a * x.a, s = std::sqrt(d);
    return x.Chain(std::acos(x.a), -1.0 / s, -x.a / (d * s));
  }
  friend HessianJet atan(const HessianJet& x) {
    const double d = 1.0 + x.a * x.a;
    return x.Chain(std::atan(x.a), 1.0 / d, -2.0 * x.a / (d * d));
  }
  // atan2(y, x) = atan(y / x) up to a constant branch offset (same
  // derivatives where x != 0); x = 0 through the swapped form.
  friend HessianJet atan2(const HessianJet& y, const HessianJet& x) {
    const double value = std::atan2(y.a, x.a);
    HessianJet r = std::abs(x.a) >= std::abs(y.a) ? atan(y / x) : -atan(x / y);
    return r + (value - r.a);
  }
  friend HessianJet abs(const HessianJet& x) { return x.a < 0.0 ? -x : x; }
  friend HessianJet fabs(const HessianJet& x) { return abs(x); }
  friend HessianJet fmax(const HessianJet& x, const HessianJet& y) { return x < y ? y : x; }
  friend HessianJet fmin(const HessianJet& x, const HessianJet& y) { return y < x ? y : x; }
  friend bool isfinite(const HessianJet& x) { return std::isfinite(x.a); }
  friend bool isnan(const HessianJet& x) { return std::isnan(x.a); }

  double a = 0.0;  // the value
  int n = 0;       // seeded variables; 0: a constant (g and H are zero, unset)
  std::array<double, K> g;                // the gradient's first n entries
  std::array<double, PackedSize(K)> h;    // the Hessian's first PackedSize(n)

 private:
  void CopyDerivatives(const HessianJet& o) {
    std::copy(o.g.begin(), o.g.begin() + o.n, g.begin());
    std::copy(o.h.begin(), o.h.begin() + PackedSize(o.n), h.begin());
  }
};

// The values of a functor and, for each, its gradient and Hessian with
// respect to some entries ("active") of its parameters concatenated.
class SecondOrderFunction {
 public:
  virtual ~SecondOrderFunction() = default;
  virtual int num_values() const = 0;
  virtual int num_parameters() const = 0;
  // The most entries Evaluate() differentiates with respect to.
  virtual int max_active() const = 0;
  // x: all the functor's parameters, concatenated.  For value r:
  // values[r], gradients[r * n + a] = d v_r / d x[active[a]], and
  // hessians[r * PackedSize(n) + PackedIndex(a, b)] (b <= a), n = active.size().
  virtual void Evaluate(const double* x, const std::vector<int>& active, double* values,
                        double* gradients, double* hessians) const = 0;
};

// For a functor F of residuals/: F::kNumResiduals values,
// F::ParameterSizes blocks, template <typename T> bool operator()(const T*..., T*).
template <typename F, typename Sizes = typename F::ParameterSizes>
class SecondOrderAutoDiff;

template <typename F, int... kSizes>
class SecondOrderAutoDiff<F, std::integer_sequence<int, kSizes...>> final
    : public SecondOrderFunction {
 public:
  static constexpr int kNumParameters = (kSizes + ...);
  // The jet's size: at most kMaxSeeded, which keeps a 7 x 7 matrix of jets
  // (the impact map's) within Eigen's 128 kB limit for objects on the stack.
  static constexpr int kMaxSeeded = 24;
  static constexpr int kJetSize = std::min(kNumParameters, kMaxSeeded);
  using Jet = HessianJet<kJetSize>;

  explicit SecondOrderAutoDiff(const F& functor) : functor_(functor) {}

  int num_values() const override { return F::kNumResiduals; }
  int num_parameters() const override { return kNumParameters; }
  int max_active() const override { return kJetSize; }

  void Evaluate(const double* x, const std::vector<int>& active, double* values,
                double* gradients, double* hessians) const override {
    const int n = static_cast<int>(active.size());
    CHECK_LE(n, kJetSize);
    std::vector<Jet> jets(kNumParameters), out(F::kNumResiduals);
    for (int p = 0; p < kNumParameters; ++p) jets[p] = Jet(x[p]);
    for (int a = 0; a < n; ++a) jets[active[a]] = Jet::Variable(x[active[a]], a, n);
    CHECK(Call(jets.data(), out.data(), std::make_index_sequence<sizeof...(kSizes)>()));
    const int m = PackedSize(n);
    for (int r = 0; r < F::kNumResiduals; ++r) {
      values[r] = out[r].a;
      for (int a = 0; a < n; ++a) gradients[r * n + a] = out[r].gradient(a);
      for (int k = 0; k < m; ++k) hessians[r * m + k] = out[r].hessian(k);
    }
  }

 private:
  static constexpr std::array<int, sizeof...(kSizes)> Offsets() {
    std::array<int, sizeof...(kSizes)> offsets = {};
    const std::array<int, sizeof...(kSizes)> sizes = {kSizes...};
    for (size_t b = 1; b < sizes.size(); ++b) offsets[b] = offsets[b - 1] + sizes[b - 1];
    return offsets;
  }
  template <std::size_t... kBlocks>
  bool Call(const Jet* x, Jet* out, std::index_sequence<kBlocks...>) const {
    constexpr std::array<int, sizeof...(kSizes)> offsets = Offsets();
    return functor_(x + offsets[kBlocks]..., out);
  }

  F functor_;
};

template <typename F>
std::shared_ptr<const SecondOrderFunction> MakeSecondOrder(const F& functor) {
  return std::make_shared<SecondOrderAutoDiff<F>>(functor);
}

}  // namespace biped

namespace Eigen {

// HessianJet in Eigen matrices (the model's Vec5, Mat5, its LLT solves), as
// Ceres does for its Jet.
template <int K>
struct NumTraits<biped::HessianJet<K>> : GenericNumTraits<double> {
  using Real = biped::HessianJet<K>;
  using NonInteger = biped::HessianJet<K>;
  using Nested = biped::HessianJet<K>;
  using Literal = biped::HessianJet<K>;
  static Real dummy_precision() { return Real(1e-12); }
  static Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static Real highest() { return Real(std::numeric_limits<double>::max()); }
  static Real lowest() { return Real(-std::numeric_limits<double>::max()); }
  static int digits10() { return NumTraits<double>::digits10(); }
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 3
  };
};

template <typename BinaryOp, int K>
struct ScalarBinaryOpTraits<biped::HessianJet<K>, double, BinaryOp> {
  using ReturnType = biped::HessianJet<K>;
};
template <typename BinaryOp, int K>
struct ScalarBinaryOpTraits<double, biped::HessianJet<K>, BinaryOp> {
  using ReturnType = biped::HessianJet<K>;
};

}  // namespace Eigen

#endif  // BIPED_SRC_HESSIAN_JET_H_
