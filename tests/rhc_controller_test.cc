// The receding horizon controller's pieces: the endpoint's velocity, the
// reference lookup, one step with a stiff endpoint, and a pushed state's solve
// against the minimizer.  (Its functors' derivatives: residuals_test.cc.)
#include <algorithm>
#include <cmath>
#include <limits>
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

// The swing clearance's bound at node 1 through the step: 0 in the first
// half, the landing profile min(h_land, v_land (T - t)) in the landing half
// (t = t' + Tc), none past T.
TEST(RhcControllerTest, SwingClearanceBoundFollowsTheLandingProfile) {
  const BipedModel model;
  const Gait gait = PaperGait();
  RhcOptions options = RhcOptions::PaperLiteral();
  options.swing_clearance = true;
  options.swing_landing_height_m = 0.005;
  options.swing_landing_slope_mps = 0.2;
  RhcController rhc(model, gait, options);
  const GaitReference reference(model, gait);
  for (int j = 0; j <= gait.N; ++j) {
    ControllerInput in;
    in.q = gait.nodes[j].q;
    in.qd = gait.nodes[j].qd;
    rhc.Compute(in);
    const double t =
        reference.NearestTime(model.Position(Point::kHip, in.q)(0)) + options.horizon_s;
    const double bound = rhc.last_swing_least_height();
    if (t > gait.T) {
      EXPECT_EQ(bound, -std::numeric_limits<double>::infinity()) << "node " << j;
    } else if (2 * t > gait.T) {
      EXPECT_DOUBLE_EQ(bound, std::min(0.005, 0.2 * (gait.T - t))) << "node " << j;
    } else {
      EXPECT_EQ(bound, 0.0) << "node " << j;
    }
  }
}

// Early in the step, the swing foot a few mm up and thrown down at 1 m/s:
// without the clearance the solution's foot is under the ground at node 1;
// with a stiff clearance (rho = 1e8 / m^2: 1 mm below costs 50, 10 N*m of
// torque for one step wu |u|^2 Tc = 1e-4) it stays within a tenth of that
// depth at the first solve.  (At the default 1e4, 1 mm costs 5e-3: the first
// solve is soft, and the multiplier updates of the following steps stiffen
// it.)
TEST(RhcControllerTest, SwingClearanceKeepsTheFootUp) {
  const BipedModel model;
  const Gait gait = PaperGait();
  const GaitNode& node = gait.nodes[3];
  ASSERT_GT(model.Position(Point::kSwingFoot, node.q)(1), 0.0);
  ControllerInput in;
  in.q = node.q;
  const Eigen::Matrix<double, 1, kNumJoints> jy = model.Jacobian(Point::kSwingFoot, node.q).row(1);
  in.qd = node.qd + jy.transpose() * (-1.0 - jy * node.qd) / jy.squaredNorm();
  ASSERT_NEAR((model.Jacobian(Point::kSwingFoot, in.q) * in.qd)(1), -1.0, 1e-9);
  double depth[2];
  for (const bool clearance : {false, true}) {
    RhcOptions options = RhcOptions::CostToGoSetting();
    options.swing_clearance = clearance;
    options.swing_clearance_rho = 1e8;
    RhcController rhc(model, gait, options);
    rhc.Compute(in);
    ASSERT_TRUE(rhc.last_summary().IsSolutionUsable());
    depth[clearance] = -model.Position(Point::kSwingFoot, rhc.last_q1())(1);
  }
  EXPECT_GT(depth[0], 0.0);
  EXPECT_LT(depth[1], 0.1 * depth[0]) << depth[1] << " vs " << depth[0];
}

}  // namespace
}  // namespace biped
