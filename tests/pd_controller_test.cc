// The PD servo of §4.4: the law, its reference, its limits.
#include <cmath>

#include "biped/bounds.h"
#include "biped/pd_controller.h"
#include "gtest/gtest.h"
#include "test_gait.h"

namespace biped {
namespace {

ControllerInput At(const Gait& gait, double s, const Vec5<double>& dq, const Vec5<double>& dqd) {
  const GaitState ref = InterpolateGait(gait, s);
  ControllerInput in;
  in.t = 10.0 + s;  // the global time must not matter
  in.time_since_impact_s = s;
  in.q = ref.q + dq;
  in.qd = ref.qd + dqd;
  return in;
}

PdGains FeedbackOnly() {
  PdGains gains;
  gains.feedforward = false;
  return gains;
}

TEST(PdControllerTest, IsStiffPdAroundTheGaitAtTheTimeSinceImpact) {
  const Gait gait = testing::MakeTestGait();
  PdController pd(gait, FeedbackOnly());
  const Vec5<double> dq(0.01, -0.02, 0.005, 0.0, 0.03), dqd(0.1, 0.2, -0.3, 0.4, -0.5);
  const double s = 0.37;
  const Vec5<double> expected = -1000.0 * dq - 10.0 * dqd;  // Kp = 1000, Kd = 10
  EXPECT_LT((pd.Compute(At(gait, s, dq, dqd)) - expected).norm(), 1e-9);
  // On the reference: no torque without feedforward, the gait's with it.
  EXPECT_LT(pd.Compute(At(gait, s, Vec5<double>::Zero(), Vec5<double>::Zero())).norm(), 1e-9);
  PdController ff(gait, PdGains());  // feedforward by default
  const Vec5<double> u_gait = InterpolateGait(gait, s).u;
  ASSERT_GT(u_gait.norm(), 10.0);
  const TorqueBounds limits = TorqueBounds::Control();  // not clipped
  ASSERT_TRUE((u_gait.array() < limits.u_max.array()).all() &&
              (u_gait.array() > limits.u_min.array()).all());
  EXPECT_LT((ff.Compute(At(gait, s, Vec5<double>::Zero(), Vec5<double>::Zero())) - u_gait).norm(),
            1e-9);
}

TEST(PdControllerTest, SaturatesAtTheControlLimits) {
  const Gait gait = testing::MakeTestGait();
  PdController pd(gait, FeedbackOnly());
  // 1 rad of error on every joint asks for 1000 N*m.
  const Vec5<double> u =
      pd.Compute(At(gait, 0.2, Vec5<double>::Constant(-1.0), Vec5<double>::Zero()));
  const TorqueBounds limits = TorqueBounds::Control();
  EXPECT_EQ(u(0), 50.0);
  for (int i = 1; i < kNumJoints; ++i) EXPECT_EQ(u(i), limits.u_max(i));
  const Vec5<double> v =
      pd.Compute(At(gait, 0.2, Vec5<double>::Constant(1.0), Vec5<double>::Zero()));
  EXPECT_EQ(v(0), -50.0);
  EXPECT_EQ(v(4), -500.0);
}

TEST(PdControllerTest, HoldsTheGaitsFinalStateAfterT) {
  const Gait gait = testing::MakeTestGait();
  PdController pd(gait, FeedbackOnly());
  ControllerInput in;
  in.time_since_impact_s = gait.T + 0.2;
  in.q = gait.nodes.back().q;
  in.qd = gait.nodes.back().qd;
  EXPECT_LT(pd.Compute(in).norm(), 1e-9);
  in.q(2) += 0.01;
  EXPECT_NEAR(pd.Compute(in)(2), -10.0, 1e-9);
}

}  // namespace
}  // namespace biped
