// The gait's cost-to-go (include/biped/cost_to_go.h): its grid, P symmetric
// positive semidefinite, the endpoint's square root, and P and g against an
// independent evaluation, the cost of the linear closed loop simulated
// forward from random perturbations.  The functors' derivatives are in
// residuals_test.cc; their values against their formulas here.
#include <cmath>
#include <iostream>
#include <memory>
#include <random>
#include <string>

#include "Eigen/Eigenvalues"
#include "biped/cost_to_go.h"
#include "biped/gait.h"
#include "biped/model.h"
#include "biped/rhc_controller.h"
#include "ceres/cost_function.h"
#include "gtest/gtest.h"
#include "residuals/cost_to_go_endpoint.h"
#include "residuals/rhc_impact_map.h"
#include "residuals/rhc_stage_cost.h"
#include "residuals/rhc_step_model.h"
#include "residuals/rhc_interval_residual.h"

namespace biped {
namespace {

const BipedModel& Model() {
  static const BipedModel model;
  return model;
}

const Gait& ExperimentGait() {
  static const Gait gait = [] {
    Gait g;
    std::string error;
    CHECK(ReadGaitFile(std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5_experiment.csv", &g,
                       &error))
        << error;
    return g;
  }();
  return gait;
}

CostToGo Compute(const CostToGoOptions& options) {
  CostToGo c;
  std::string why;
  EXPECT_TRUE(CostToGo::Compute(Model(), ExperimentGait(), options, &c, &why)) << why;
  return c;
}

const CostToGo& Discounted() {
  static const CostToGo c = Compute(CostToGoOptions());
  return c;
}

using Vec15 = Eigen::Matrix<double, 15, 1>;

// The running cost of a node's step at (dx, du), less its value at zero.
double StageCost(const CostToGoNode& n, const Vec10& dx, const Vec5<double>& du) {
  Vec15 z;
  z << dx, du;
  return 0.5 * z.dot(n.H * z) + n.grad.dot(z);
}

// The discounted cost of the linear closed loop (the LQ policy, the affine
// steps and the impact's saltation and defect) from dx at node `start`, over
// `strides` strides, less the same from dx = 0: the forward evaluation of
// V(dx) - V(0) = 1/2 dx^T P dx + g^T dx.
double ClosedLoopCost(const CostToGo& c, int start, const Vec10& dx0, int strides,
                      const Vec5<double>& first_du_offset) {
  const std::vector<CostToGoNode>& nodes = c.nodes();
  const int last = static_cast<int>(nodes.size()) - 1;
  auto run = [&](const Vec10& from, const Vec5<double>& offset) {
    Vec10 dx = from;
    double cost = 0.0, discount = 1.0;
    int k = start;
    bool first = true;
    for (int stride = 0; stride < strides;) {
      if (k == last) {
        dx = c.saltation() * dx + c.impact_defect();
        k = 0;
        ++stride;
        continue;
      }
      const CostToGoNode& n = nodes[k];
      Vec5<double> du = -n.K * dx - n.k;
      if (first) du += offset;
      first = false;
      cost += discount * StageCost(n, dx, du);
      dx = n.A * dx + n.B * du + n.d;
      discount *= n.gamma;
      ++k;
    }
    return cost;
  };
  return run(dx0, first_du_offset) - run(Vec10::Zero(), Vec5<double>::Zero());
}

TEST(CostToGoTest, GridEndsAtTheImpactWithStepsOfTc) {
  const CostToGo& c = Discounted();
  const std::vector<CostToGoNode>& nodes = c.nodes();
  const double tc = CostToGoOptions().step_s;
  ASSERT_GE(nodes.size(), 3u);
  EXPECT_EQ(nodes.front().s, 0.0);
  EXPECT_EQ(nodes.back().s, ExperimentGait().T);
  EXPECT_GT(nodes[0].h, 0.0);
  EXPECT_LE(nodes[0].h, tc + 1e-12);
  for (size_t k = 1; k + 1 < nodes.size(); ++k) EXPECT_NEAR(nodes[k].h, tc, 1e-12) << k;
  EXPECT_NEAR(nodes[1].x(0), InterpolateGait(ExperimentGait(), nodes[1].s).q(0), 1e-15);
  EXPECT_EQ(c.NearestNode(ExperimentGait().T + 0.005), static_cast<int>(nodes.size()) - 1);
  EXPECT_EQ(c.NearestNode(nodes[5].s + 0.4 * tc), 5);
}

TEST(CostToGoTest, PeriodicSymmetricPositiveSemidefinite) {
  const CostToGo& c = Discounted();
  EXPECT_GT(c.strides(), 1);
  EXPECT_LT(c.last_change(), CostToGoOptions().tolerance);
  for (const CostToGoNode& n : c.nodes()) {
    const double scale = n.P.cwiseAbs().maxCoeff();
    EXPECT_LT((n.P - n.P.transpose()).cwiseAbs().maxCoeff(), 1e-14 * scale) << n.s;
    const Eigen::SelfAdjointEigenSolver<Mat10> eig(n.P);
    EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-10 * eig.eigenvalues().maxCoeff()) << n.s;
    // The endpoint's square root: R^T R = P (but for the floored
    // eigenvalues, <= 1e-12 of the largest) and R^T c = g.
    EXPECT_LT((n.R.transpose() * n.R - n.P).cwiseAbs().maxCoeff(), 1e-9 * scale) << n.s;
    EXPECT_LT((n.R.transpose() * n.c - n.g).cwiseAbs().maxCoeff(),
              1e-6 * std::max(1.0, n.g.cwiseAbs().maxCoeff()))
        << n.s;
  }
}

// The periodic solution is a fixed point: one more stride from node 0's P and
// g through the impact gives them back (checked by the recursion itself, to
// the tolerance); here the forward check, independent of the recursion's
// algebra: the closed loop's cost from random dx against the expansion.
TEST(CostToGoTest, ExpansionIsTheClosedLoopCost) {
  const CostToGo& c = Discounted();
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (const int start : {0, 1, 40, static_cast<int>(c.nodes().size()) - 2}) {
    const CostToGoNode& n = c.nodes()[start];
    for (int trial = 0; trial < 5; ++trial) {
      Vec10 dx;
      for (int i = 0; i < 10; ++i) dx(i) = (i < 5 ? 0.01 : 0.1) * normal(rng);
      const double expected = 0.5 * dx.dot(n.P * dx) + n.g.dot(dx);
      const double simulated = ClosedLoopCost(c, start, dx, 60, Vec5<double>::Zero());
      EXPECT_NEAR(simulated, expected, 1e-8 * std::abs(expected) + 1e-14)
          << "node " << start << " trial " << trial;
    }
  }
}

// The LQ policy is optimal: any other first torque costs more.
TEST(CostToGoTest, PolicyIsOptimal) {
  const CostToGo& c = Discounted();
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  Vec10 dx;
  for (int i = 0; i < 10; ++i) dx(i) = (i < 5 ? 0.01 : 0.1) * normal(rng);
  const double best = ClosedLoopCost(c, 20, dx, 60, Vec5<double>::Zero());
  for (int trial = 0; trial < 10; ++trial) {
    Vec5<double> offset;
    for (int i = 0; i < 5; ++i) offset(i) = normal(rng);
    offset(0) = 0.0;  // the ankle's torque is not free (ankle_torque_fixed)
    EXPECT_GT(ClosedLoopCost(c, 20, dx, 60, offset), best) << trial;
  }
}

// eq. 20 in the expansion: the linear closed loop ends every stride at the
// gait's q2..q5 (q1 is the event's), whatever the perturbation.
TEST(CostToGoTest, LastStepEndsAtTheFinalPosture) {
  const CostToGo& c = Discounted();
  ASSERT_TRUE(CostToGoOptions().final_posture_fixed && CostToGoOptions().ankle_torque_fixed);
  const std::vector<CostToGoNode>& nodes = c.nodes();
  std::mt19937 rng(17);
  std::normal_distribution<double> normal;
  Vec10 dx;
  for (int i = 0; i < 10; ++i) dx(i) = (i < 5 ? 0.01 : 0.1) * normal(rng);
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    const CostToGoNode& n = nodes[k];
    const Vec5<double> du = -n.K * dx - n.k;
    EXPECT_EQ(du(0), 0.0);  // the ankle's torque stays the gait's
    dx = n.A * dx + n.B * du + n.d;
  }
  EXPECT_LT(dx.segment<4>(1).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(dx.tail<5>().cwiseAbs().maxCoeff(), 1e-6);  // the rates are free
}

TEST(CostToGoTest, UndiscountedIsPeriodicToo) {
  CostToGoOptions o;
  o.discounted = false;
  const CostToGo c = Compute(o);
  EXPECT_LT(c.last_change(), o.tolerance);
  for (const CostToGoNode& n : c.nodes()) EXPECT_EQ(n.gamma, 1.0);
}

TEST(CostToGoTest, RejectsBadOptions) {
  CostToGoOptions o;
  o.step_s = 0.0;
  CostToGo c;
  std::string why;
  EXPECT_FALSE(CostToGo::Compute(Model(), ExperimentGait(), o, &c, &why));
  EXPECT_NE(why.find("step_s"), std::string::npos) << why;
}

// --- The functors' values against their formulas.

Vec10 RandomState(std::mt19937* rng) {
  std::uniform_real_distribution<double> q(-0.5, 0.5), qd(-2, 2);
  Vec10 x;
  for (int i = 0; i < 5; ++i) {
    x(i) = q(*rng);
    x(5 + i) = qd(*rng);
  }
  return x;
}

TEST(CostToGoFunctorsTest, StepModelIsTheRhcStencilWithTheDynamicsSolved) {
  std::mt19937 rng(3);
  const double h = 0.01;
  for (int trial = 0; trial < 10; ++trial) {
    const Vec10 x = RandomState(&rng);
    Vec5<double> u;
    for (int i = 0; i < 5; ++i) u(i) = 50.0 * std::sin(trial + i);
    Vec10 x1;
    ASSERT_TRUE(RhcStepModel(&Model(), h)(x.data(), u.data(), x1.data()));
    // The RHC's dynamics defect is zero at that q(1), and qd(1) is its end velocity.
    double ghost[5], defect[5];
    RhcGhostNode(x1.data(), x.data() + 5, h, ghost);
    DynamicsConstraint(&Model(), 1)(ghost, x.data(), x1.data(), u.data(), &h, defect);
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(defect[i], 0.0, 1e-9);
      EXPECT_NEAR(x1(5 + i), RhcEndVelocity(x1(i), x(i), x(5 + i), h), 1e-12);
    }
  }
}

TEST(CostToGoFunctorsTest, StageCostIsTheRunningCost) {
  std::mt19937 rng(5);
  const double h = 0.01, wu = 1e-4, wv = 1e2, wr = 1e-6, vd = 0.5;
  const Vec2<double> kNoForce = Vec2<double>::Zero();
  const RhcStageCost stage(&Model(), h, std::exp(-1.0), wu, wv, wr, vd);
  for (int trial = 0; trial < 10; ++trial) {
    const Vec10 x = RandomState(&rng);
    Vec5<double> u;
    for (int i = 0; i < 5; ++i) u(i) = 30.0 * std::cos(trial + 2 * i);
    Eigen::Matrix<double, 7, 1> r;
    ASSERT_TRUE(stage(x.data(), u.data(), r.data()));
    const Vec5<double> q = x.head<5>(), qd = x.tail<5>();
    const Vec5<double> qdd = Model().ForwardDynamics(q, qd, u, kNoForce);
    const double v = Model().Velocity(Point::kHip, q, qd)(0);
    const double f1h = Model().GroundReaction(q, qd, qdd, kNoForce)(0);
    const double expected = h * (wu * u.squaredNorm() + wv * (v - vd) * (v - vd) + wr * f1h * f1h);
    EXPECT_NEAR(r.squaredNorm(), expected, 1e-9 * expected);
  }
}

TEST(CostToGoFunctorsTest, ImpactMapIsTheModelsImpact) {
  std::mt19937 rng(9);
  const Vec10 x = RandomState(&rng);
  Vec10 x_plus;
  ASSERT_TRUE(RhcImpactMap(&Model())(x.data(), x_plus.data()));
  const ImpactResult<double> impact =
      Model().Impact(Vec5<double>(x.head<5>()), Vec5<double>(x.tail<5>()));
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(x_plus(i), impact.q_plus(i));
    EXPECT_NEAR(x_plus(5 + i), impact.qd_plus(i), 1e-12);
  }
}

TEST(CostToGoFunctorsTest, EndpointIsTheDiscountedExpansion) {
  const CostToGo& c = Discounted();
  const CostToGoNode& n = c.nodes()[30];
  RhcConstants state;
  CostToGoConstants expansion;
  const double tc = 0.01, gamma = std::exp(-tc);
  for (int i = 0; i < 5; ++i) {
    state.q0[i] = n.x(i) - 0.01 * n.x(5 + i);
    state.qd0[i] = n.x(5 + i) + 0.1 * std::sin(i);
  }
  Eigen::Map<Eigen::Matrix<double, 10, 10, Eigen::RowMajor>>(expansion.r) = n.R;
  for (int i = 0; i < 10; ++i) {
    expansion.reference[i] = n.x(i);
    expansion.c[i] = n.c(i);
  }
  expansion.sqrt_discount = std::sqrt(gamma);
  const CostToGoEndpoint endpoint(tc, &state, &expansion);
  // 1/2 ||r||^2 - gamma (g^T dx + 1/2 dx^T P dx) is the same constant at any q(1).
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> step(-0.01, 0.01);
  double constant = 0.0;
  for (int trial = 0; trial < 5; ++trial) {
    Vec5<double> q1;
    for (int i = 0; i < 5; ++i) q1(i) = n.x(i) + step(rng);
    Vec10 r, dx;
    ASSERT_TRUE(endpoint(q1.data(), r.data()));
    for (int i = 0; i < 5; ++i) {
      dx(i) = q1(i) - n.x(i);
      dx(5 + i) = RhcEndVelocity(q1(i), state.q0[i], state.qd0[i], tc) - n.x(5 + i);
    }
    const double value = 0.5 * r.squaredNorm() - gamma * (n.g.dot(dx) + 0.5 * dx.dot(n.P * dx));
    if (trial == 0) constant = value;
    EXPECT_NEAR(value, constant, 1e-9 * std::max(1.0, std::abs(constant)));
  }
}

// The RHC's torque at the state x, once the dynamics' multipliers have
// settled (50 solves from the same state).
Vec5<double> SettledTorque(RhcController* rhc, const Vec10& x) {
  ControllerInput in;
  in.q = x.head<5>();
  in.qd = x.tail<5>();
  Vec5<double> u;
  for (int step = 0; step < 50; ++step) u = rhc->Compute(in);
  return u;
}

// The RHC with the cost-to-go endpoint is the Bellman step: at the gait's
// state of a node (the expansion of the next node then the endpoint's, t' + Tc
// on the grid), once the dynamics' multipliers have settled, its torque is the
// LQ policy's.  At x = xo the RHC problem is the LQ one exactly (the step, the
// torque and friction terms are linear or quadratic in u), where no box is
// active: the ankle's torque free in the expansion (the RHC's |u1| <= 50 box
// inactive) and nodes before the stance knee reaches its bound.
TEST(CostToGoControllerTest, RhcStepIsTheLqPolicy) {
  RhcOptions options = RhcOptions::CostToGoSetting();
  options.cost_to_go.ankle_torque_fixed = false;
  options.cost_to_go.gait_fixed_point = false;  // J1's own gradient
  for (const int node : {5, 20, 40}) {
    RhcController rhc(Model(), ExperimentGait(), options);
    const CostToGoNode& n = rhc.cost_to_go()->nodes()[node - 1];
    const Vec5<double> u = SettledTorque(&rhc, n.x);
    const Vec5<double> lq = n.u_nominal - n.k;
    EXPECT_LT((u - lq).cwiseAbs().maxCoeff(), 1e-6) << "node " << node << ": " << u.transpose()
                                                     << " vs " << lq.transpose();
    EXPECT_GT((lq - n.u_nominal).cwiseAbs().maxCoeff(), 1.0);  // not the nominal torque
  }
}

// With the gait as the fixed point (the setting's default), the corrected
// linear term zeroes each step's torque gradient at the nominal torques:
// grad_u + gamma B^T (P' d + g') = 0, P' and g' the next node's; and the RHC
// on the gait's state of a node applies the nominal torque, where J1's own
// gradient gives a feed-forward away from it (the test above: > 1 N*m).
TEST(CostToGoControllerTest, WithTheGaitAsFixedPointTheRhcOnTheGaitAppliesTheNominalTorque) {
  CostToGoOptions o;
  o.gait_fixed_point = true;
  const CostToGo c = Compute(o);
  const std::vector<CostToGoNode>& nodes = c.nodes();
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    const CostToGoNode& n = nodes[k];
    const Vec5<double> gradient =
        n.grad.tail<5>() + n.gamma * n.B.transpose() * (nodes[k + 1].P * n.d + nodes[k + 1].g);
    EXPECT_LT(gradient.cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, n.grad.cwiseAbs().maxCoeff()))
        << "step " << k;
  }
  const CostToGo plain = Compute(CostToGoOptions());
  EXPECT_EQ(plain.nodes()[10].P, nodes[10].P);  // only g changes
  EXPECT_GT((plain.nodes()[10].g - nodes[10].g).cwiseAbs().maxCoeff(), 1e-3);

  RhcOptions options = RhcOptions::CostToGoSetting();
  ASSERT_TRUE(options.cost_to_go.gait_fixed_point);
  options.cost_to_go.ankle_torque_fixed = false;
  for (const int node : {5, 20, 40}) {
    RhcController rhc(Model(), ExperimentGait(), options);
    const CostToGoNode& n = rhc.cost_to_go()->nodes()[node - 1];
    const Vec5<double> u = SettledTorque(&rhc, n.x);
    EXPECT_LT((u - n.u_nominal).cwiseAbs().maxCoeff(), 1e-6)
        << "node " << node << ": " << u.transpose() << " vs " << n.u_nominal.transpose();
  }
}

// sum_i w_i grad^2 f_i (f the one-step model) in z = (x, u) by second
// differences of f's values, independent of StepModelHessians' differences
// of the autodiff Jacobian.  (Nested Jets would be the exact check, but the
// model's templates mix double and T, which ceres::Jet<ceres::Jet<>> does not
// support.)
Eigen::Matrix<double, 15, 15> WeightedHessianByValues(double h, const Vec10& x,
                                                     const Vec5<double>& u, const Vec10& w) {
  std::unique_ptr<ceres::CostFunction> step(RhcStepModel::Create(&Model(), h));
  Eigen::Matrix<double, 15, 1> z;
  z << x, u;
  auto value = [&](const Eigen::Matrix<double, 15, 1>& at) {
    Vec10 f;
    const double* params[2] = {at.data(), at.data() + 10};
    CHECK(step->Evaluate(params, f.data(), nullptr));
    return w.dot(f);
  };
  Eigen::Matrix<double, 15, 15> hessian;
  for (int a = 0; a < 15; ++a) {
    for (int b = 0; b < 15; ++b) {
      const double da = 1e-4 * std::max(1.0, std::abs(z(a)));
      const double db = 1e-4 * std::max(1.0, std::abs(z(b)));
      Eigen::Matrix<double, 15, 1> ea = Eigen::Matrix<double, 15, 1>::Zero(), eb = ea;
      ea(a) = da;
      eb(b) = db;
      hessian(a, b) = (value(z + ea + eb) - value(z + ea - eb) - value(z - ea + eb) +
                       value(z - ea - eb)) / (4.0 * da * db);
    }
  }
  return hessian;
}

TEST(CostToGoSecondOrderTest, StepModelHessiansMatchSecondDifferences) {
  std::mt19937 rng(23);
  std::normal_distribution<double> normal;
  const std::vector<CostToGoNode>& nodes = Discounted().nodes();
  for (const int k : {0, 17, 45, static_cast<int>(nodes.size()) - 2}) {
    const CostToGoNode& n = nodes[k];
    Vec10 x = n.x, w;
    Vec5<double> u = n.u_nominal;
    for (int i = 0; i < 10; ++i) {
      x(i) += (i < 5 ? 0.05 : 0.5) * normal(rng);
      w(i) = normal(rng);
    }
    for (int i = 0; i < 5; ++i) u(i) += 5.0 * normal(rng);
    std::vector<Eigen::Matrix<double, 15, 15>> hessians;
    StepModelHessians(Model(), n.h, x, u, &hessians);
    Eigen::Matrix<double, 15, 15> differences = Eigen::Matrix<double, 15, 15>::Zero();
    for (int i = 0; i < 10; ++i) differences += w(i) * hessians[i];

    const Eigen::Matrix<double, 15, 15> exact =
        WeightedHessianByValues(n.h, x, u, w);
    const double scale = exact.cwiseAbs().maxCoeff();
    EXPECT_GT(scale, 1e-3);
    EXPECT_LT((differences - exact).cwiseAbs().maxCoeff(), 1e-5 * scale) << k;
    // The step is linear in the torque: no curvature in u.
    const Mat5<double> uu = differences.bottomRightCorner<5, 5>();
    EXPECT_LT(uu.cwiseAbs().maxCoeff(), 1e-9 * scale) << k;
    std::cout << "node " << k << ": |differences - values| "
              << (differences - exact).cwiseAbs().maxCoeff() << " of " << scale << "\n";
  }
}

CostToGoOptions SecondOrderOptions() {
  CostToGoOptions o;
  o.second_order = true;
  return o;
}

TEST(CostToGoSecondOrderTest, PeriodicSymmetricPositiveSemidefinite) {
  const CostToGo c = Compute(SecondOrderOptions());
  EXPECT_LT(c.last_change(), CostToGoOptions().tolerance);
  double curvature = 0.0;
  for (const CostToGoNode& n : c.nodes()) {
    const double scale = n.P.cwiseAbs().maxCoeff();
    EXPECT_LT((n.P - n.P.transpose()).cwiseAbs().maxCoeff(), 1e-14 * scale) << n.s;
    const Eigen::SelfAdjointEigenSolver<Mat10> eig(n.P);
    EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-10 * eig.eigenvalues().maxCoeff()) << n.s;
    curvature = std::max(curvature, n.curvature.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(curvature, 0.0);
  // Gauss-Newton's carries none.
  for (const CostToGoNode& n : Discounted().nodes()) EXPECT_EQ(n.curvature.norm(), 0.0);
  std::cout << "second order: " << c.strides() << " strides, " << c.regularized_steps()
            << " regularized steps (largest shift " << c.max_regularization()
            << "), floored eigenvalues " << c.floored_eigenvalues() << ", min ratio "
            << c.min_eigenvalue_ratio() << ", largest |curvature| " << curvature
            << ", |multiplier| max " << std::abs(c.Multipliers().front()) << "\n";
}

// RollOut against the same loop written out here from the functors.
TEST(CostToGoSecondOrderTest, RollOutIsThePolicyOnTheNonlinearModel) {
  CostToGoOptions without_gradient;  // its roll-out stays finite
  without_gradient.stage_gradient = false;
  const CostToGo c = Compute(without_gradient);
  const std::vector<CostToGoNode>& nodes = c.nodes();
  Vec10 x0 = nodes.front().x;
  x0(1) += 0.01;
  std::vector<double> rolled;
  c.RollOut(Model(), x0, 1, &rolled);
  ASSERT_EQ(rolled.size(), 1u);
  Vec10 x = x0;
  std::vector<double> expected(1, 0.0);
  for (int stride = 0; stride < 1; ++stride) {
    expected[stride] = (x - nodes.front().x).head<5>().cwiseAbs().maxCoeff();
    for (size_t k = 0; k + 1 < nodes.size(); ++k) {
      const CostToGoNode& n = nodes[k];
      const Vec5<double> u = n.u_nominal - n.K * (x - n.x) - n.k;
      std::unique_ptr<ceres::CostFunction> step(RhcStepModel::Create(&Model(), n.h));
      const double* params[2] = {x.data(), u.data()};
      Vec10 next;
      ASSERT_TRUE(step->Evaluate(params, next.data(), nullptr));
      x = next;
      expected[stride] =
          std::max(expected[stride], (x - nodes[k + 1].x).head<5>().cwiseAbs().maxCoeff());
    }
  }
  EXPECT_GE(rolled[0], 0.01);
  EXPECT_TRUE(std::isfinite(rolled[0]));
  EXPECT_EQ(rolled[0], expected[0]);
  // Past the first stride the next impact's state enters.
  std::vector<double> longer;
  c.RollOut(Model(), x0, 2, &longer);
  ASSERT_EQ(longer.size(), 2u);
  EXPECT_EQ(longer[0], rolled[0]);
  EXPECT_GT(longer[1], 0.0);
  for (const bool second_order : {false, true}) {
    CostToGoOptions o;
    o.second_order = second_order;
    for (const bool stage_gradient : {true, false}) {
      o.stage_gradient = stage_gradient;
      const CostToGo ctg = Compute(o);
      std::vector<double> dev;
      ctg.RollOut(Model(), ctg.nodes().front().x, 3, &dev);
      std::cout << "roll-out, second_order " << second_order << ", stage_gradient "
                << stage_gradient << ": max |q - qo| per stride, rad " << dev[0] << " " << dev[1]
                << " " << dev[2] << "\n";
    }
  }
}

// The RHC with the second-order cost-to-go is DDP's Bellman step: about a
// gait state its torque's derivative in x is the DDP policy's -K (the one-step
// problem has the nonlinear step, whose curvature the second-order terms
// carry; Gauss-Newton's gain is further off).  Not exactly: the recursion
// takes the curvature at the nominal torque uo, the RHC at its solution
// uo - k, and P is projected onto the semidefinite cone.  (At node 5, no box
// active, neither gain matches the RHC's: both 0.20 off of 0.45 N*m.)
TEST(CostToGoSecondOrderTest, RhcGainIsTheDdpPolicy) {
  RhcOptions options = RhcOptions::CostToGoSetting();
  options.cost_to_go.ankle_torque_fixed = false;
  options.cost_to_go.second_order = true;
  CostToGoOptions gn_options;
  gn_options.ankle_torque_fixed = false;
  const CostToGo gn = Compute(gn_options);
  std::mt19937 rng(29);
  std::normal_distribution<double> normal;
  for (const int node : {20, 40}) {
    RhcController rhc(Model(), ExperimentGait(), options);
    const CostToGoNode& n = rhc.cost_to_go()->nodes()[node - 1];
    auto torque = [&](const Vec10& x) { return SettledTorque(&rhc, x); };
    for (int trial = 0; trial < 3; ++trial) {
      Vec10 dx;
      for (int i = 0; i < 10; ++i) dx(i) = (i < 5 ? 1e-4 : 1e-3) * normal(rng);
      const Vec5<double> slope = (torque(n.x + dx) - torque(n.x - dx)) / 2.0;
      const Vec5<double> ddp = -n.K * dx, gauss_newton = -gn.nodes()[node - 1].K * dx;
      const double ddp_error = (slope - ddp).cwiseAbs().maxCoeff();
      const double gn_error = (slope - gauss_newton).cwiseAbs().maxCoeff();
      EXPECT_LT(ddp_error, gn_error / 3.0) << "node " << node << " trial " << trial;
      std::cout << "node " << node << ": |slope - DDP| " << ddp_error << ", |slope - GN| "
                << gn_error << ", |slope| " << slope.cwiseAbs().maxCoeff() << "\n";
    }
  }
}

}  // namespace
}  // namespace biped
