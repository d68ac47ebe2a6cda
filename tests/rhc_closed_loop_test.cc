// The receding horizon controller in the closed loop of the hybrid simulator
// (the paper's §4 with the stance foot pinned, as its model has it), on the
// gait with a 5 mm landing clearance (data/gait_vd0.5_landing5mm.csv).
#include <string>

#include "biped/gait.h"
#include "biped/rhc_controller.h"
#include "biped/simulator.h"
#include "gtest/gtest.h"

namespace biped {
namespace {

class RhcClosedLoopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(ReadGaitFile(std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5_landing5mm.csv",
                             &gait_, &error))
        << error;
    options_.fall.contact = ContactModel::kPinned;
    start_.state = {gait_.nodes.front().q, gait_.nodes.front().qd};
  }

  SimulationResult Run(const RhcOptions& rhc_options) {
    RhcController rhc(model_, gait_, rhc_options);
    const RobotState reference{gait_.nodes.front().q, gait_.nodes.front().qd};
    SimulationResult result = Simulate(options_, start_, reference, &rhc);
    max_defect_ = rhc.max_dynamics_defect();
    return result;
  }

  const BipedModel model_;
  Gait gait_;
  SimulationOptions options_;
  InitialState start_;
  double max_defect_ = 0.0;
};

// E0: no push, perfect model: the loop settles on an orbit near the gait.
TEST_F(RhcClosedLoopTest, WalksOnAnOrbitNearTheGait) {
  const SimulationResult r = Run(RhcOptions());
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s << ": "
                       << r.fall_detail;
  ASSERT_GE(r.impacts.size(), 6u);
  // Near the gait (a distance in rad and rad/s; the RHC's own cost differs
  // from the gait's, so not on it), and not drifting away.
  for (size_t k = 1; k < r.impacts.size(); ++k) {
    EXPECT_LT(r.impacts[k].poincare_error, 1.0) << "impact " << k;
  }
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.05);
  EXPECT_LT(max_defect_, 1e-6);  // the penalty keeps eq. 18
}

// A 10 N*s push at 2.21 s: survived, and back near E0's orbit.  (On the
// perfect model our RHC's limit is 12-14 N*s, below the paper's 40; README.)
TEST_F(RhcClosedLoopTest, RecoversFromATenNewtonSecondPush) {
  options_.impulse_ns = 10.0;
  const SimulationResult r = Run(RhcOptions());
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s;
  ASSERT_GE(r.impacts.size(), 5u);
  EXPECT_LT(r.impacts.back().poincare_error, 1.0);
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.05);
}

// E2: the paper's 40 N*s push with the torso 50 % heavier than the model.
TEST_F(RhcClosedLoopTest, SurvivesThePushWithTheHeavyTorso) {
  options_.impulse_ns = 40.0;
  options_.torso_mass_scale = 1.5;
  const SimulationResult r = Run(RhcOptions());
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s;
  EXPECT_GE(r.impacts.size(), 6u);
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.05);
}

// E3: from rest (q = 0, qd = 0) it starts walking.
TEST_F(RhcClosedLoopTest, StartsWalkingFromRest) {
  start_.state = RobotState();
  const SimulationResult r = Run(RhcOptions());
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s;
  EXPECT_GE(r.impacts.size(), 5u);
  EXPECT_LT(r.impacts.back().poincare_error, 1.0);
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.05);
}

// E1: the paper's 40 N*s push on the perfect model.  The robot survives and
// returns to E0's own orbit: over 20 s, the last impacts' Poincare errors are
// within 1e-2 of E0's over 20 s (E0's orbit wobbles between 0.454 and 0.459)
// and the speed of the last 2 s within 5 % of E0's.  At 6 s (the issue's
// run) it is not there yet: after the push it walks with short quick steps
// for ~4 s (README).  Every solve converges.
TEST_F(RhcClosedLoopTest, SurvivesTheFortyNewtonSecondPushAndReturnsToTheOrbit) {
  options_.duration_s = 20.0;
  const SimulationResult e0 = Run(RhcOptions());
  ASSERT_FALSE(e0.fell);
  ASSERT_GE(e0.impacts.size(), 3u);

  options_.impulse_ns = 40.0;
  RhcController rhc(model_, gait_, RhcOptions());
  const RobotState reference{gait_.nodes.front().q, gait_.nodes.front().qd};
  const SimulationResult r = Simulate(options_, start_, reference, &rhc);
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s << ": "
                       << r.fall_detail;
  EXPECT_EQ(rhc.iteration_limit_hits(), 0);
  EXPECT_LT(rhc.max_dynamics_defect(), 1e-3);
  EXPECT_LT(rhc.max_torque_bound_violation(), 1e-3);
  ASSERT_GE(r.impacts.size(), 3u);
  for (size_t k = r.impacts.size() - 3; k < r.impacts.size(); ++k) {
    const size_t k0 = e0.impacts.size() - (r.impacts.size() - k);
    EXPECT_NEAR(r.impacts[k].poincare_error, e0.impacts[k0].poincare_error, 1e-2)
        << "impact " << k << " at " << r.impacts[k].t;
  }
  EXPECT_NEAR(r.mean_speed_last_2s, e0.mean_speed_last_2s, 0.05 * e0.mean_speed_last_2s);
}

// With the torque box as Ceres bounds and the solver stopped at 20
// iterations (this project's earlier RHC), the same push is lost: the
// solves after the push stall on the bounds, the applied torque leaves the
// robot taking a short step whose impact leaves the old stance foot moving
// down (the model's lift-off assumption fails: an independent check through
// BipedModel::Impact on the recorded pre-impact state), and the swing foot
// scuffs before it can clear the ground.
TEST_F(RhcClosedLoopTest, WithStalledSolvesE1FallsWhereTheImpactMapsLiftOffFails) {
  options_.impulse_ns = 40.0;
  RhcOptions stalled;
  stalled.torque_bounds_as_penalty = false;
  stalled.max_iterations = 20;
  stalled.function_tolerance = 1e-6;
  stalled.use_nonmonotonic_steps = false;
  const SimulationResult r = Run(stalled);
  ASSERT_TRUE(r.fell);
  EXPECT_EQ(r.fall_reason, FallReason::kScuffing);
  ASSERT_FALSE(r.impacts.empty());
  const ImpactRecord& last = r.impacts.back();
  EXPECT_GT(last.t, options_.impulse_time_s);
  EXPECT_LT(r.fall_time_s - last.t, 0.05);
  const ImpactResult<double> impact = model_.Impact(last.minus.q, last.minus.qd);
  EXPECT_LT(impact.old_stance_foot_velocity(1), 0.0);
  EXPECT_DOUBLE_EQ(last.old_stance_foot_velocity(1), impact.old_stance_foot_velocity(1));
  EXPECT_NE(r.fall_detail.find("no lift-off"), std::string::npos) << r.fall_detail;
  // Every earlier impact lifted the old stance foot.
  for (size_t k = 0; k + 1 < r.impacts.size(); ++k) {
    EXPECT_GT(r.impacts[k].old_stance_foot_velocity(1), 0.0) << "impact " << k;
  }
}

// The paper's literal endpoint weights fall without any push, within two
// steps (the evidence for the working setting; README).
TEST_F(RhcClosedLoopTest, PaperLiteralEndpointFallsWithoutAPush) {
  const SimulationResult r = Run(RhcOptions::PaperLiteral());
  EXPECT_TRUE(r.fell);
  EXPECT_LT(r.fall_time_s, 2.0);
  EXPECT_LE(r.impacts.size(), 1u);
}

}  // namespace
}  // namespace biped
