// Every residual functor's autodiff Jacobian against numerical
// differentiation (ceres::GradientChecker) at random points, plus checks of
// each functor's value against a direct evaluation of its formula.
#include <cmath>
#include <memory>
#include <string>
#include <random>
#include <vector>

#include "biped/bounds.h"
#include "biped/io.h"
#include "biped/model.h"
#include "ceres/gradient_checker.h"
#include "gtest/gtest.h"
#include "residuals/discretization.h"
#include "residuals/dynamics_residual.h"
#include "residuals/friction_cost.h"
#include "residuals/joint_rate_bound_residual.h"
#include "residuals/penalty.h"
#include "residuals/periodicity_residual.h"
#include "residuals/speed_cost.h"
#include "residuals/swing_foot_height_residual.h"
#include "residuals/torque_cost.h"

namespace biped {
namespace {

constexpr int kPoints = 20;
constexpr int kN = 50;

class RandomPoint {
 public:
  explicit RandomPoint(unsigned seed) : rng_(seed) {}
  // A posture inside Table 2's box, and neighbours a small step away, so that
  // the finite differences of eq. 13-14 give velocities of a few rad/s.
  std::vector<double> Q() {
    std::vector<double> q(kNumJoints);
    for (int i = 0; i < kNumJoints; ++i) {
      q[i] = std::uniform_real_distribution<double>(bounds_.q_min(i), bounds_.q_max(i))(rng_);
    }
    return q;
  }
  std::vector<double> Near(const std::vector<double>& q, double scale) {
    std::vector<double> out = q;
    for (double& v : out) v += scale * std::uniform_real_distribution<double>(-1, 1)(rng_);
    return out;
  }
  std::vector<double> U() {
    std::vector<double> u(kNumJoints);
    for (double& v : u) v = std::uniform_real_distribution<double>(-100, 100)(rng_);
    return u;
  }
  double Duration() { return std::uniform_real_distribution<double>(0.5, 1.0)(rng_); }
  double Uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }

 private:
  std::mt19937 rng_;
  StateBounds bounds_;
};

// GradientChecker differentiates numerically by Ridders' extrapolation, whose
// first step is 2^5 max(s, s |x|) for s = ridders_relative_initial_step_size:
// with the default s = 1e-2 that is 0.32 rad, too far for the 5x5 solves of
// the friction and impact terms (off by 1e-3 relative) and across the kinks of
// the one-sided constraints.  s = 1e-5 starts at 3.2e-4 and agrees with the
// Jets to ~1e-10.
void ExpectGradientsMatch(const ceres::CostFunction* cost,
                          std::vector<std::vector<double>> blocks, const char* what) {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-5;
  ceres::GradientChecker checker(cost, static_cast<const std::vector<const ceres::Manifold*>*>(
                                           nullptr),
                                 options);
  std::vector<double*> params;
  for (auto& b : blocks) params.push_back(b.data());
  ceres::GradientChecker::ProbeResults results;
  const double tolerance = 1e-6;
  std::string at;
  for (const auto& b : blocks) {
    at += "\n ";
    for (double v : b) at += " " + FormatDouble(v);
  }
  EXPECT_TRUE(checker.Probe(params.data(), tolerance, &results))
      << what << " at" << at << "\n" << results.error_log;
  EXPECT_LT(results.maximum_relative_error, tolerance) << what;
}

TEST(ResidualsTest, DynamicsResidualGradients) {
  const BipedModel model;
  DynamicsResidual::PenaltyType penalty(ConstraintKind::kEquality, 3.0);
  double c[5] = {0.1, -0.2, 0.3, 0.0, 1.0};
  penalty.UpdateMultipliers(c);  // a nonzero shift
  std::unique_ptr<ceres::CostFunction> cost(DynamicsResidual::Create(&model, kN, &penalty));
  RandomPoint r(1);
  for (int k = 0; k < kPoints; ++k) {
    const auto q = r.Q();
    ExpectGradientsMatch(cost.get(), {r.Near(q, 0.05), q, r.Near(q, 0.05), r.U(), {r.Duration()}},
                         "dynamics");
  }
}

TEST(ResidualsTest, DynamicsResidualValueIsEquationOfMotion) {
  const BipedModel model;
  DynamicsResidual::PenaltyType penalty(ConstraintKind::kEquality, 4.0);
  const DynamicsResidual f(&model, kN, &penalty);
  RandomPoint r(2);
  const auto q = r.Q(), qp = r.Near(q, 0.05), qn = r.Near(q, 0.05), u = r.U();
  const double T = 0.8, dt = T / kN;
  Vec5<double> qd, qdd;
  for (int i = 0; i < 5; ++i) {
    qd(i) = (qn[i] - qp[i]) / (2 * dt);
    qdd(i) = (qn[i] - 2 * q[i] + qp[i]) / (dt * dt);
  }
  const Vec5<double> expected =
      model.InverseDynamics(Vec5<double>(q.data()), qd, qdd, Vec2<double>(0, 0)) -
      Vec5<double>(u.data());
  double residual[5];
  ASSERT_TRUE(f(qp.data(), q.data(), qn.data(), u.data(), &T, residual));
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(residual[i], 2.0 * expected(i), 1e-9);
}

TEST(ResidualsTest, TorqueCostGradientsAndValue) {
  RandomPoint r(3);
  for (int k = 0; k < kPoints; ++k) {
    const int node = k % kN;
    const NodeWeight w(node, kN, std::exp(-1.0), NodeWeight::Horizon::kInfinite);
    std::unique_ptr<ceres::CostFunction> cost(TorqueCost::Create(w, 1e-4));
    ExpectGradientsMatch(cost.get(), {r.U(), {r.Duration()}}, "torque");
  }
  // r^T r = wu w_j |u|^2 with w_j = eps^(j T / N) (T / N) / (1 - eps^T).
  const double T = 0.8, eps = std::exp(-1.0);
  const NodeWeight w(10, kN, eps, NodeWeight::Horizon::kInfinite);
  const TorqueCost f(w, 1e-4);
  const double u[5] = {0, 10, -20, 30, 5};
  double res[5];
  ASSERT_TRUE(f(u, &T, res));
  double rr = 0, uu = 0;
  for (int i = 0; i < 5; ++i) rr += res[i] * res[i], uu += u[i] * u[i];
  const double wj = std::pow(eps, 10 * T / kN) * (T / kN) / (1 - std::pow(eps, T));
  EXPECT_NEAR(rr, 1e-4 * wj * uu, 1e-15);
  // The finite horizon of eq. 30 has no 1 / (1 - eps^T).
  const NodeWeight wf(0, 1, eps, NodeWeight::Horizon::kFinite);
  EXPECT_NEAR(wf(0.01), 0.01, 1e-17);
}

TEST(ResidualsTest, SpeedCostGradientsAndValue) {
  const BipedModel model;
  RandomPoint r(4);
  for (int k = 0; k < kPoints; ++k) {
    const NodeWeight w(k, kN, std::exp(-1.0), NodeWeight::Horizon::kInfinite);
    std::unique_ptr<ceres::CostFunction> cost(SpeedCost::Create(&model, kN, w, 100.0, 0.5));
    const auto q = r.Q();
    ExpectGradientsMatch(cost.get(), {r.Near(q, 0.05), q, r.Near(q, 0.05), {r.Duration()}},
                         "speed");
  }
  // The hip's velocity by finite differences of its position along the node
  // stencil: (p_hip(q(j+1)) - p_hip(q(j-1))) / (2 dt) to first order.
  const double T = 0.8, dt = T / kN;
  const NodeWeight w(0, kN, std::exp(-1.0), NodeWeight::Horizon::kInfinite);
  const SpeedCost f(&model, kN, w, 1.0, 0.0);
  const Vec5<double> q(0.1, -0.2, 0.1, -0.1, 0.2), step(1e-6, -2e-6, 1e-6, 3e-6, 0);
  const Vec5<double> qp = q - step, qn = q + step;
  double res;
  ASSERT_TRUE(f(qp.data(), q.data(), qn.data(), &T, &res));
  const double v = (model.Position(Point::kHip, qn)(0) - model.Position(Point::kHip, qp)(0)) /
                   (2 * dt);
  EXPECT_NEAR(res / std::sqrt(w(T)), v, 1e-9);
}

TEST(ResidualsTest, FrictionCostGradients) {
  const BipedModel model;
  RandomPoint r(5);
  for (int k = 0; k < kPoints; ++k) {
    const NodeWeight w(k, kN, std::exp(-1.0), NodeWeight::Horizon::kInfinite);
    std::unique_ptr<ceres::CostFunction> cost(FrictionCost::Create(&model, kN, w, 1e-6));
    const auto q = r.Q();
    ExpectGradientsMatch(cost.get(), {r.Near(q, 0.05), q, r.Near(q, 0.05), {r.Duration()}},
                         "friction");
  }
}

TEST(ResidualsTest, PeriodicityResidualGradients) {
  const BipedModel model;
  PeriodicityResidual::PenaltyType penalty(ConstraintKind::kEquality, 2.0);
  std::unique_ptr<ceres::CostFunction> cost(PeriodicityResidual::Create(&model, kN, &penalty));
  RandomPoint r(6);
  for (int k = 0; k < kPoints; ++k) {
    const auto q0 = r.Q(), qe = r.Q();
    ExpectGradientsMatch(cost.get(),
                         {r.Near(q0, 0.05), q0, r.Near(q0, 0.05), r.Near(qe, 0.1),
                          r.Near(qe, 0.05), qe, {r.Duration()}},
                         "periodicity");
  }
}

TEST(ResidualsTest, PeriodicityResidualIsZeroOnAnImpactConsistentPair) {
  const BipedModel model;
  PeriodicityResidual::PenaltyType penalty(ConstraintKind::kEquality, 1.0);
  const PeriodicityResidual f(&model, kN, &penalty);
  const double T = 0.8, dt = T / kN;
  // End of a step: q(N-2), q(N-1), q(N) on a line with velocity qd_end.
  const Vec5<double> q_end(0.32, -0.07, -0.16, -0.41, 0.07), qd_end(0.8, -0.5, 0.3, 1.0, -1.0);
  const Vec5<double> q_b1 = q_end - dt * qd_end, q_b2 = q_end - 2 * dt * qd_end;
  const ImpactResult<double> imp = model.Impact(q_end, qd_end);
  // Start of the next: q(0) = q+, and q(-1), q(1) with central velocity qd+.
  const Vec5<double> q0 = imp.q_plus, qg = q0 - dt * imp.qd_plus, q1 = q0 + dt * imp.qd_plus;
  double res[10];
  ASSERT_TRUE(f(qg.data(), q0.data(), q1.data(), q_b2.data(), q_b1.data(), q_end.data(), &T, res));
  for (double v : res) EXPECT_NEAR(v, 0.0, 1e-12);
}

// The one-sided residuals have a kink where c + lambda / rho = 0; no
// derivative exists there, so the points are drawn clear of it (farther than
// the numerical steps reach), on both sides.
constexpr double kKinkMargin = 0.3;

TEST(ResidualsTest, SwingFootHeightResidualGradients) {
  const BipedModel model;
  RandomPoint r(7);
  int active = 0;
  for (int k = 0; k < kPoints;) {
    SwingFootHeightResidual::PenaltyType penalty(ConstraintKind::kInequality, 5.0);
    const double min_height = r.Uniform(0.0, 0.1);
    const SwingFootHeightResidual f(&model, min_height, &penalty);
    const auto q = r.Q();
    double c;
    f.Constraint(q.data(), &c);
    if (std::abs(c) < 0.01 * kKinkMargin) continue;
    active += c > 0;
    std::unique_ptr<ceres::CostFunction> cost(
        SwingFootHeightResidual::Create(&model, min_height, &penalty));
    ExpectGradientsMatch(cost.get(), {q}, "swing foot height");
    ++k;
  }
  EXPECT_GT(active, 0);  // both sides were probed
  EXPECT_LT(active, kPoints);
}

TEST(ResidualsTest, JointRateBoundResidualGradients) {
  RandomPoint r(8);
  const StateBounds b;
  int active = 0;
  for (int k = 0; k < kPoints;) {
    JointRateBoundResidual::PenaltyType penalty(ConstraintKind::kInequality, 5.0);
    const auto stencil = k % 2 ? JointRateBoundResidual::Stencil::kCentral
                               : JointRateBoundResidual::Stencil::kBackward;
    const JointRateBoundResidual f(kN, stencil, b.qd_min, b.qd_max, &penalty);
    // Steps of up to 0.1 rad over dt = T / 50: some rates leave the box.
    const auto q = r.Q(), qa = r.Near(q, 0.1), qc = r.Near(q, 0.1);
    const double T = r.Duration();
    double c[10];
    f.Constraint(qa.data(), q.data(), qc.data(), &T, c);
    bool near_kink = false;
    for (double ci : c) near_kink |= std::abs(ci) < kKinkMargin;
    if (near_kink) continue;
    for (double ci : c) active += ci > 0;
    std::unique_ptr<ceres::CostFunction> cost(
        JointRateBoundResidual::Create(kN, stencil, b.qd_min, b.qd_max, &penalty));
    ExpectGradientsMatch(cost.get(), {qa, q, qc, {T}}, "joint rate");
    ++k;
  }
  EXPECT_GT(active, 0);
}

TEST(ResidualsTest, PenaltyIsTheAugmentedLagrangian) {
  // 1/2 r^2 - (lambda c + rho c^2 / 2) is independent of c where active.
  Penalty<1> eq(ConstraintKind::kEquality, 7.0);
  const double c0 = 0.3;
  eq.UpdateMultipliers(&c0);  // lambda = 2.1
  EXPECT_DOUBLE_EQ(eq.lambda()[0], 2.1);
  double r;
  for (double c : {-1.0, 0.0, 0.5}) {
    eq.Apply(&c, &r);
    EXPECT_NEAR(0.5 * r * r - (2.1 * c + 3.5 * c * c), 0.5 * 2.1 * 2.1 / 7.0, 1e-12);
  }
  Penalty<1> ineq(ConstraintKind::kInequality, 7.0);
  const double satisfied = -1.0;
  ineq.UpdateMultipliers(&satisfied);
  EXPECT_EQ(ineq.lambda()[0], 0.0);  // projected
  ineq.Apply(&satisfied, &r);
  EXPECT_EQ(r, 0.0);
  const double violated = 0.2;
  ineq.Apply(&violated, &r);
  EXPECT_NEAR(r, std::sqrt(7.0) * 0.2, 1e-15);
}

}  // namespace
}  // namespace biped
