// The receding horizon controller's pieces: the endpoint's velocity, the
// reference lookup, one step with a stiff endpoint, and a pushed state's solve
// against the minimizer.  (Its functors' derivatives: residuals_test.cc.)
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>

#include "biped/gait.h"
#include "biped/gait_reference.h"
#include "biped/rhc_controller.h"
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
  const Vec5<double> target = rhc.last_reference().head<kNumJoints>();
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
// with the dynamics kept.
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
}

}  // namespace
}  // namespace biped
