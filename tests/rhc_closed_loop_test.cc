// The receding horizon controller in the closed loop of the hybrid simulator
// (the paper's §4 with the stance foot pinned, as its model has it), on the
// experiments' gait (data/gait_vd0.5_experiment.csv, its landing stated in
// continuous time: README, "The experiments' gait").
#include <algorithm>
#include <cmath>
#include <limits>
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
    ASSERT_TRUE(ReadGaitFile(std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5_experiment.csv",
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
    iteration_limit_hits_ = rhc.iteration_limit_hits();
    max_torque_violation_ = rhc.max_torque_bound_violation();
    return result;
  }

  const BipedModel model_;
  Gait gait_;
  SimulationOptions options_;
  InitialState start_;
  double max_defect_ = 0.0;
  int iteration_limit_hits_ = 0;
  double max_torque_violation_ = 0.0;
};

// E0's own orbit wobbles from impact to impact (by ~0.013 in the Poincare
// error), so "on E0's orbit" is: each of the run's last two impacts within
// 1e-2 of one of E0's last three.
void ExpectOnTheOrbitOf(const SimulationResult& e0, const SimulationResult& r) {
  ASSERT_GE(e0.impacts.size(), 3u);
  ASSERT_GE(r.impacts.size(), 2u);
  for (size_t k = r.impacts.size() - 2; k < r.impacts.size(); ++k) {
    double nearest = std::numeric_limits<double>::infinity();
    for (size_t j = e0.impacts.size() - 3; j < e0.impacts.size(); ++j) {
      nearest = std::min(nearest, std::abs(r.impacts[k].poincare_error -
                                           e0.impacts[j].poincare_error));
    }
    EXPECT_LT(nearest, 1e-2) << "impact " << k << " at " << r.impacts[k].t << ": "
                             << r.impacts[k].poincare_error;
  }
}

// E0: no push, perfect model: the loop settles on an orbit near the gait:
// the post-impact posture within 0.03 rad of the gait's, the step within 1 %
// and its period within 2 % of the gait's, the Poincare error settled (the
// last four within 0.02 of each other).  It is near the gait, not on it: the
// RHC's cost differs from the gait's, and with Tc = 30 ms it lands with the
// swing leg's rates ~1 rad/s off the gait's (a Poincare error of ~1.35).
TEST_F(RhcClosedLoopTest, WalksOnAnOrbitNearTheGait) {
  const SimulationResult r = Run(RhcOptions());
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s << ": "
                       << r.fall_detail;
  ASSERT_GE(r.impacts.size(), 6u);
  const double step = r.impacts.back().step_length_m;
  const double period = r.impacts.back().t - r.impacts[r.impacts.size() - 2].t;
  EXPECT_LT((r.impacts.back().plus.q - gait_.nodes.front().q).cwiseAbs().maxCoeff(), 0.03);
  EXPECT_NEAR(step, model_.Position(Point::kSwingFoot, gait_.nodes.back().q)(0), 0.01 * step);
  EXPECT_NEAR(period, gait_.T, 0.02 * gait_.T);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t k = r.impacts.size() - 4; k < r.impacts.size(); ++k) {
    lo = std::min(lo, r.impacts[k].poincare_error);
    hi = std::max(hi, r.impacts[k].poincare_error);
  }
  EXPECT_LT(hi - lo, 0.02);
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.025);
  EXPECT_LT(max_defect_, 1e-6);  // the penalty keeps eq. 18
}

// A 10 N*s push at 2.21 s: survived, and back on E0's orbit by 6 s.
TEST_F(RhcClosedLoopTest, RecoversFromATenNewtonSecondPush) {
  const SimulationResult e0 = Run(RhcOptions());
  options_.impulse_ns = 10.0;
  const SimulationResult r = Run(RhcOptions());
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s;
  ExpectOnTheOrbitOf(e0, r);
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.025);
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

// E3: from rest (q = 0, qd = 0) it starts walking and is on E0's orbit by
// 6 s.
TEST_F(RhcClosedLoopTest, StartsWalkingFromRest) {
  const SimulationResult e0 = Run(RhcOptions());
  start_.state = RobotState();
  const SimulationResult r = Run(RhcOptions());
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s;
  EXPECT_GE(r.impacts.size(), 5u);
  ExpectOnTheOrbitOf(e0, r);
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.025);
}

// E1, the acceptance: the paper's 40 N*s push on the perfect model,
// 6 s.  No fall; back on E0's orbit; the speed of the last 2 s within 5 % of
// 0.5 m/s; every solve converged with the dynamics kept.
TEST_F(RhcClosedLoopTest, SurvivesTheFortyNewtonSecondPushAndReturnsToTheOrbit) {
  const SimulationResult e0 = Run(RhcOptions());
  ASSERT_FALSE(e0.fell);

  options_.impulse_ns = 40.0;
  const SimulationResult r = Run(RhcOptions());
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s << ": "
                       << r.fall_detail;
  EXPECT_EQ(iteration_limit_hits_, 0);
  EXPECT_LT(max_defect_, 1e-3);
  EXPECT_LT(max_torque_violation_, 1e-3);
  ExpectOnTheOrbitOf(e0, r);
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.025);
}

// The paper's Tc = 10 ms with the working Sf (this project's earlier
// default) walks E0 on this gait, but E1's push makes it fall within a
// second (the swing foot scuffs), where the earlier gait with 5 mm at the
// nodes (data/gait_vd0.5_landing5mm.csv, removed after d189b87) survived it
// and was back on E0's orbit after 20 s.  Tc = 10 ms is sensitive to the
// landing (README, "The experiments' gait"); the working Tc = 30 ms is not.
TEST_F(RhcClosedLoopTest, WithTheTenMillisecondHorizonE1Falls) {
  RhcOptions tc10;
  tc10.horizon_s = 0.01;
  const SimulationResult e0 = Run(tc10);
  ASSERT_FALSE(e0.fell) << FallReasonName(e0.fall_reason) << " at " << e0.fall_time_s;
  options_.impulse_ns = 40.0;
  const SimulationResult r = Run(tc10);
  EXPECT_TRUE(r.fell);
  EXPECT_LT(r.fall_time_s, 3.5);
}

// The cost-to-go endpoint (Tc = 10 ms, Table 2's weights only), its linear
// term making the gait the one-step problem's fixed point: E0 walks 6 s on an
// orbit near the gait (Poincare error measured 0.26-0.41 at every impact,
// against the working setting's ~1.35) at the gait's speed.  With J1's own
// gradient instead it scuffs within two seconds (README, "The gait's
// cost-to-go as the endpoint").
TEST_F(RhcClosedLoopTest, CostToGoEndpointWalksNearTheGaitWithTheGaitAsFixedPoint) {
  const RhcOptions setting = RhcOptions::CostToGoSetting();
  ASSERT_TRUE(setting.cost_to_go.gait_fixed_point);
  options_.duration_s = 6.0;
  const SimulationResult r = Run(setting);
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << " at " << r.fall_time_s;
  EXPECT_GE(r.impacts.size(), 6u);
  for (const ImpactRecord& impact : r.impacts) {
    EXPECT_LT(impact.poincare_error, 0.5) << "impact at " << impact.t;
  }
  EXPECT_NEAR(r.mean_speed_last_2s, 0.5, 0.025);
  EXPECT_EQ(iteration_limit_hits_, 0);

  RhcOptions own_gradient = setting;
  own_gradient.cost_to_go.gait_fixed_point = false;
  const SimulationResult falls = Run(own_gradient);
  EXPECT_TRUE(falls.fell);
  EXPECT_LT(falls.fall_time_s, 2.0);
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
