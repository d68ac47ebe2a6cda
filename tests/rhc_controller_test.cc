// The receding horizon controller's pieces: its functors against numerical
// derivatives, the reference lookup, and one step with a stiff endpoint.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>

#include "biped/gait.h"
#include "biped/gait_reference.h"
#include "biped/rhc_controller.h"
#include "ceres/gradient_checker.h"
#include "gtest/gtest.h"
#include "residuals/endpoint_cost.h"
#include "residuals/rhc_interval_residual.h"

namespace biped {
namespace {

Gait PaperGait() {
  Gait gait;
  std::string error;
  CHECK(ReadGaitFile(std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5.csv", &gait, &error))
      << error;
  return gait;
}

void ExpectGradientsMatch(const ceres::CostFunction* cost, std::vector<double*> params) {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-5;  // see residuals_test.cc
  ceres::GradientChecker checker(cost, static_cast<const std::vector<const ceres::Manifold*>*>(
                                           nullptr),
                                 options);
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(params.data(), 1e-6, &results)) << results.error_log;
}

TEST(RhcControllerTest, FunctorGradients) {
  const BipedModel model;
  const Gait gait = PaperGait();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double tc = 0.01;
  const StateBounds sb;
  const NodeWeight w(0, 1, std::exp(-1.0), NodeWeight::Horizon::kFinite);
  DynamicsResidual::PenaltyType dyn(ConstraintKind::kEquality, 1e4);
  JointRateBoundResidual::PenaltyType rate(ConstraintKind::kInequality, 1e2);
  JointLimitResidual::PenaltyType limit(ConstraintKind::kInequality, 1e2);
  for (int k = 0; k < 10; ++k) {
    const GaitNode& node = gait.nodes[5 * k];
    RhcConstants constants;
    for (int i = 0; i < kNumJoints; ++i) {
      constants.q0[i] = node.q(i);
      constants.qd0[i] = node.qd(i) + 0.5 * unit(rng);
      constants.reference[i] = node.q(i) + 0.01 * unit(rng);
      constants.reference[5 + i] = node.qd(i) + 0.2 * unit(rng);
    }
    // A q(1) clear of the one-sided constraints' kinks: the gait presses
    // the knees against their bounds, so q(1) is moved off them.
    double q1[5], u0[5];
    for (int i = 0; i < kNumJoints; ++i) {
      q1[i] = node.q(i) + tc * node.qd(i) + 1e-4 * unit(rng);
      q1[i] = std::clamp(q1[i], sb.q_min(i) + 0.01, sb.q_max(i) - 0.01);
      u0[i] = node.u(i) + 10 * unit(rng);
    }
    const RhcIntervalResidual interval(
        tc, &constants, DynamicsResidual(&model, 1, &dyn), TorqueCost(w, 1e-4),
        SpeedCost(&model, 1, w, 100, 0.5), FrictionCost(&model, 1, w, 1e-6),
        JointRateBoundResidual(1, JointRateBoundResidual::Stencil::kBackward, sb.qd_min,
                               sb.qd_max, &rate),
        JointLimitResidual(sb.q_min, sb.q_max, &limit));
    std::unique_ptr<ceres::CostFunction> a(RhcIntervalResidual::Create(interval));
    ExpectGradientsMatch(a.get(), {q1, u0});
    const double sf[10] = {1, 2, 3, 4, 5, 1e-3, 2e-3, 3e-3, 4e-3, 5e-3};
    std::unique_ptr<ceres::CostFunction> b(EndpointCost::Create(sf, tc, &constants));
    ExpectGradientsMatch(b.get(), {q1});
  }
}

TEST(RhcControllerTest, EndpointVelocityIsTheBackwardDifference) {
  RhcConstants c;
  for (int i = 0; i < 5; ++i) {
    c.q0[i] = 0.1 * i;
    c.qd0[i] = 1.0 - 0.3 * i;
  }
  const double sf[10] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1};
  const double tc = 0.01;
  const EndpointCost cost(sf, tc, &c);
  double q1[5], r[10];
  for (int i = 0; i < 5; ++i) q1[i] = c.q0[i] + 0.02 * (i + 1);
  ASSERT_TRUE(cost(q1, r));
  for (int i = 0; i < 5; ++i) {
    const double ghost = q1[i] - 2 * tc * c.qd0[i];
    EXPECT_NEAR(r[5 + i], (3 * q1[i] - 4 * c.q0[i] + ghost) / (2 * tc), 1e-12);
  }
}

TEST(RhcControllerTest, ReferenceFindsTheGaitTimeByTheHip) {
  const BipedModel model;
  const Gait gait = PaperGait();
  const GaitReference reference(model, gait);
  ASSERT_TRUE(reference.monotonic());
  for (int j = 0; j <= gait.N; j += 7) {
    const double hip = model.Position(Point::kHip, gait.nodes[j].q)(0);
    EXPECT_NEAR(reference.NearestTime(hip), gait.nodes[j].t, 1e-4) << "node " << j;
  }
  EXPECT_EQ(reference.NearestTime(-5.0), 0.0);
  EXPECT_EQ(reference.NearestTime(5.0), gait.T);
  // Past T the pre-impact motion continues.
  const GaitState past = reference.StateAt(gait.T + 0.004);
  EXPECT_LT((past.q - (gait.nodes.back().q + 0.004 * gait.nodes.back().qd)).norm(), 1e-15);
}

TEST(RhcControllerTest, StiffEndpointLandsOnTheReference) {
  const BipedModel model;
  const Gait gait = PaperGait();
  RhcOptions options;
  options.endpoint_weights = {1, 1, 1, 1, 1, 0, 0, 0, 0, 0};
  options.endpoint_scale = 1e8;
  options.scale_by_torque_authority = false;
  RhcController rhc(model, gait, options);
  const GaitNode& node = gait.nodes[20];
  ControllerInput in;
  in.q = node.q;
  in.qd = node.qd;
  const Vec5<double> u = rhc.Compute(in);
  ASSERT_TRUE(rhc.last_summary().IsSolutionUsable());
  const Vec5<double> target(rhc.constants().reference);
  EXPECT_LT((rhc.last_q1() - target).cwiseAbs().maxCoeff(), 1e-7);
  // The reference is the gait 10 ms ahead: reaching it from the gait takes
  // about the gait's torque.
  EXPECT_LT((u - node.u).cwiseAbs().maxCoeff(), 5.0) << u.transpose() << " vs "
                                                      << node.u.transpose();
  EXPECT_LT(rhc.last_dynamics_defect(), 1e-3);
}

// The state 10 ms into a push like E1's (40 N*s at the hip in mid-step): the
// joint rates leave Table 2's box and the torques saturate.  With h = 1 the
// problem is convex (linear dynamics in q(1), u(0) at the fixed x(t); convex
// one-sided penalties), so a converged solve is the unique minimizer: the
// default solve reaches it (checked against a far tighter, far longer solve)
// with the dynamics kept.  The torque box as Ceres bounds does not get there
// in 20 iterations (its projected steps crawl: the reason for the default;
// RhcOptions::torque_bounds_as_penalty).
ControllerInput PushedState(const BipedModel& model, const Gait& gait) {
  const GaitNode& node = gait.nodes[25];
  const Mat5<double> M = model.MassMatrix(node.q);
  const Vec2<double> impulse(40.0, 0.0);
  ControllerInput in;
  in.q = node.q;
  in.qd = node.qd + M.ldlt().solve(model.Jacobian(Point::kHip, node.q).transpose() * impulse);
  return in;
}

TEST(RhcControllerTest, PushedStateSolveReachesTheMinimizer) {
  const BipedModel model;
  const Gait gait = PaperGait();
  const ControllerInput in = PushedState(model, gait);
  ASSERT_GT(in.qd.cwiseAbs().maxCoeff(), 5.0);  // outside the qd box

  RhcController rhc(model, gait, RhcOptions());
  const Vec5<double> u = rhc.Compute(in);
  EXPECT_EQ(rhc.last_summary().termination_type, ceres::CONVERGENCE)
      << rhc.last_summary().message;
  EXPECT_LT(rhc.last_dynamics_defect(), 1e-2);

  RhcOptions tight;
  tight.function_tolerance = 1e-16;
  tight.max_iterations = 5000;
  tight.use_nonmonotonic_steps = false;
  RhcController reference(model, gait, tight);
  const Vec5<double> u_ref = reference.Compute(in);
  EXPECT_LT((u - u_ref).cwiseAbs().maxCoeff(), 1e-2) << u.transpose() << " vs "
                                                     << u_ref.transpose();
  // Some torque is at its bound: the case the penalty is for.
  const TorqueBounds bounds = TorqueBounds::Control();
  EXPECT_TRUE(((u_ref - bounds.u_max).cwiseAbs().minCoeff() < 1e-3) ||
              ((u_ref - bounds.u_min).cwiseAbs().minCoeff() < 1e-3))
      << u_ref.transpose();
  EXPECT_LT(rhc.max_torque_bound_violation(), 1e-2);

  RhcOptions bounded;
  bounded.torque_bounds_as_penalty = false;
  bounded.max_iterations = 20;
  RhcController ceres_bounds(model, gait, bounded);
  ceres_bounds.Compute(in);
  EXPECT_EQ(ceres_bounds.last_summary().termination_type, ceres::NO_CONVERGENCE);
  EXPECT_GT(ceres_bounds.last_summary().final_cost, 1.01 * reference.last_summary().final_cost);
}

}  // namespace
}  // namespace biped
