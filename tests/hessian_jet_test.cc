// HessianJet (src/hessian_jet.h): every operation's second derivatives
// against closed forms and against central differences of Ceres' Jet
// gradients, and the seeding of a subset of a functor's parameters.
#include "src/hessian_jet.h"

#include <cmath>
#include <utility>
#include <vector>

#include "ceres/jet.h"
#include "gtest/gtest.h"

namespace biped {
namespace {

using J3 = HessianJet<3>;

// The packed Hessian of a jet as a dense 3 x 3.
double Entry(const J3& f, int i, int j) {
  return i >= j ? f.hessian(PackedIndex(i, j)) : f.hessian(PackedIndex(j, i));
}

struct Unary {
  const char* name;
  J3 (*jet)(const J3&);
  double x, f0, f1, f2;  // at x: f, f', f''
};

TEST(HessianJetTest, ElementaryFunctionsMatchTheirClosedForms) {
  const double x = 0.4;
  const std::vector<Unary> cases = {
      {"sin", [](const J3& v) { return sin(v); }, x, std::sin(x), std::cos(x), -std::sin(x)},
      {"cos", [](const J3& v) { return cos(v); }, x, std::cos(x), -std::sin(x), -std::cos(x)},
      {"tan", [](const J3& v) { return tan(v); }, x, std::tan(x),
       1 / (std::cos(x) * std::cos(x)), 2 * std::tan(x) / (std::cos(x) * std::cos(x))},
      {"exp", [](const J3& v) { return exp(v); }, x, std::exp(x), std::exp(x), std::exp(x)},
      {"log", [](const J3& v) { return log(v); }, x, std::log(x), 1 / x, -1 / (x * x)},
      {"sqrt", [](const J3& v) { return sqrt(v); }, x, std::sqrt(x), 0.5 / std::sqrt(x),
       -0.25 / (x * std::sqrt(x))},
      {"pow 2.5", [](const J3& v) { return pow(v, 2.5); }, x, std::pow(x, 2.5),
       2.5 * std::pow(x, 1.5), 3.75 * std::pow(x, 0.5)},
      {"asin", [](const J3& v) { return asin(v); }, x, std::asin(x), 1 / std::sqrt(1 - x * x),
       x / std::pow(1 - x * x, 1.5)},
      {"acos", [](const J3& v) { return acos(v); }, x, std::acos(x), -1 / std::sqrt(1 - x * x),
       -x / std::pow(1 - x * x, 1.5)},
      {"atan", [](const J3& v) { return atan(v); }, x, std::atan(x), 1 / (1 + x * x),
       -2 * x / ((1 + x * x) * (1 + x * x))},
      {"3 / x", [](const J3& v) { return 3.0 / v; }, x, 3 / x, -3 / (x * x), 6 / (x * x * x)},
      {"x * x", [](const J3& v) { return v * v; }, x, x * x, 2 * x, 2.0},
      {"1 - x / 2", [](const J3& v) { return 1.0 - v / 2.0; }, x, 1 - x / 2, -0.5, 0.0},
      {"abs(-x)", [](const J3& v) { return abs(-v); }, x, x, 1.0, 0.0},
  };
  for (const Unary& c : cases) {
    const J3 v = J3::Variable(c.x, 1, 2);  // the second of two variables
    const J3 f = c.jet(v);
    EXPECT_NEAR(f.a, c.f0, 1e-14) << c.name;
    EXPECT_NEAR(f.gradient(1), c.f1, 1e-13) << c.name;
    EXPECT_NEAR(Entry(f, 1, 1), c.f2, 1e-12) << c.name;
    EXPECT_EQ(f.gradient(0), 0.0) << c.name;
    EXPECT_EQ(Entry(f, 1, 0), 0.0) << c.name;
    EXPECT_EQ(Entry(f, 0, 0), 0.0) << c.name;
  }
}

// A function of three variables through every binary operation and most
// unary ones, templated like the functors of residuals/.
template <typename T>
T Mixed(const T& x, const T& y, const T& z) {
  using std::atan2;
  using std::cos;
  using std::exp;
  using std::log;
  using std::sin;
  using std::sqrt;
  T f = sin(x * y) / z + sqrt(x) * exp(y) - log(z) * atan2(y, x);
  f += 2.0 * cos(x - z) * (y + 1.0) - (z / (x * x + 1.0));
  f -= atan2(x, z - 3.0) * y;  // |x| < |z - 3|: the other branch of atan2
  f *= 1.5;
  f /= (2.0 + y * z);
  return f;
}

TEST(HessianJetTest, HessianOfAMixedFunctionMatchesDifferencesOfJetGradients) {
  const double p[3] = {0.7, -0.3, 1.3};
  const J3 f = Mixed(J3::Variable(p[0], 0, 3), J3::Variable(p[1], 1, 3), J3::Variable(p[2], 2, 3));
  using Jet = ceres::Jet<double, 3>;
  auto gradient = [](const double* q) {
    const Jet r = Mixed(Jet(q[0], 0), Jet(q[1], 1), Jet(q[2], 2));
    return std::make_pair(r.a, r.v);
  };
  const auto [value, grad] = gradient(p);
  EXPECT_NEAR(f.a, value, 1e-14);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(f.gradient(i), grad(i), 1e-13);
  for (int j = 0; j < 3; ++j) {
    const double h = 1e-5;
    double plus[3] = {p[0], p[1], p[2]}, minus[3] = {p[0], p[1], p[2]};
    plus[j] += h;
    minus[j] -= h;
    const auto gp = gradient(plus).second, gm = gradient(minus).second;
    for (int i = 0; i < 3; ++i) {
      // Central differences: O(h^2) + O(eps / h) ~ 1e-10 here.
      EXPECT_NEAR(Entry(f, i, j), (gp(i) - gm(i)) / (2 * h), 1e-8) << i << ", " << j;
    }
  }
}

// Two parameter blocks, sizes 2 and 1: v = (x0^2 x1 sin(z), x0 + z^2 / x1).
struct TwoBlocks {
  static constexpr int kNumResiduals = 2;
  using ParameterSizes = std::integer_sequence<int, 2, 1>;
  template <typename T>
  bool operator()(const T* x, const T* z, T* v) const {
    using std::sin;
    v[0] = x[0] * x[0] * x[1] * sin(z[0]);
    v[1] = x[0] + z[0] * z[0] / x[1];
    return true;
  }
};

TEST(HessianJetTest, SecondOrderFunctionDifferentiatesAlongTheActiveEntriesOnly) {
  const std::shared_ptr<const SecondOrderFunction> f = MakeSecondOrder(TwoBlocks());
  EXPECT_EQ(f->num_values(), 2);
  EXPECT_EQ(f->num_parameters(), 3);
  const double x[3] = {0.8, 1.7, 0.6};
  // All three: the closed form.
  std::vector<double> values(2), gradients(2 * 3), hessians(2 * PackedSize(3));
  f->Evaluate(x, {0, 1, 2}, values.data(), gradients.data(), hessians.data());
  const double s = std::sin(x[2]), c = std::cos(x[2]);
  EXPECT_DOUBLE_EQ(values[0], x[0] * x[0] * x[1] * s);
  EXPECT_DOUBLE_EQ(gradients[2], x[0] * x[0] * x[1] * c);
  EXPECT_DOUBLE_EQ(hessians[PackedIndex(1, 0)], 2 * x[0] * s);
  EXPECT_DOUBLE_EQ(hessians[PackedIndex(2, 2)], -x[0] * x[0] * x[1] * s);
  EXPECT_DOUBLE_EQ(hessians[PackedSize(3) + PackedIndex(2, 1)], -2 * x[2] / (x[1] * x[1]));
  // x1 held constant: the active entries 0 and 2 become variables 0 and 1.
  std::vector<double> v2(2), g2(2 * 2), h2(2 * PackedSize(2));
  f->Evaluate(x, {0, 2}, v2.data(), g2.data(), h2.data());
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(v2[r], values[r]);
    EXPECT_EQ(g2[r * 2 + 0], gradients[r * 3 + 0]);
    EXPECT_EQ(g2[r * 2 + 1], gradients[r * 3 + 2]);
    EXPECT_EQ(h2[r * 3 + PackedIndex(0, 0)], hessians[r * 6 + PackedIndex(0, 0)]);
    EXPECT_EQ(h2[r * 3 + PackedIndex(1, 0)], hessians[r * 6 + PackedIndex(2, 0)]);
    EXPECT_EQ(h2[r * 3 + PackedIndex(1, 1)], hessians[r * 6 + PackedIndex(2, 2)]);
  }
}

}  // namespace
}  // namespace biped
