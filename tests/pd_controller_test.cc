// The PD servo of §4.4: the law, its reference, its limits, and each of the
// options that read what §4.4 leaves open.
#include <cmath>
#include <limits>

#include "biped/bounds.h"
#include "biped/io.h"
#include "biped/model.h"
#include "biped/pd_controller.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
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

PdOptions FeedbackOnly() {
  PdOptions options;
  options.feedforward = false;
  options.reference = PdReference::kTimeSinceImpact;
  options.past_end = PdPastEnd::kHold;
  options.ankle_torque_limit_nm = 50.0;
  options.knee_hip_torque_limit_nm = 500.0;
  return options;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(PdControllerTest, IsStiffPdAroundTheGaitAtTheTimeSinceImpact) {
  const Gait gait = testing::MakeTestGait();
  PdController pd(gait, FeedbackOnly());
  const Vec5<double> dq(0.01, -0.02, 0.005, 0.0, 0.03), dqd(0.1, 0.2, -0.3, 0.4, -0.5);
  const double s = 0.37;
  const Vec5<double> expected = -1000.0 * dq - 10.0 * dqd;  // Kp = 1000, Kd = 10
  EXPECT_LT((pd.Compute(At(gait, s, dq, dqd)) - expected).norm(), 1e-9);
  // On the reference: no torque without feedforward, the gait's with it.
  EXPECT_LT(pd.Compute(At(gait, s, Vec5<double>::Zero(), Vec5<double>::Zero())).norm(), 1e-9);
  PdOptions with_feedforward = FeedbackOnly();
  with_feedforward.feedforward = true;
  PdController ff(gait, with_feedforward);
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

TEST(PdControllerTest, TorqueLimitsAreOptionsAndInfinityIsNone) {
  const Gait gait = testing::MakeTestGait();
  const ControllerInput far = At(gait, 0.2, Vec5<double>::Constant(-1.0), Vec5<double>::Zero());
  PdOptions options = FeedbackOnly();
  options.ankle_torque_limit_nm = 500.0;  // Table 2's 500 on the ankle too
  EXPECT_EQ(PdController(gait, options).Compute(far)(0), 500.0);
  options.ankle_torque_limit_nm = kInf;
  options.knee_hip_torque_limit_nm = kInf;
  PdController unlimited(gait, options);
  // 1 rad on every joint: Kp * 1 rad, unclipped.
  EXPECT_LT((unlimited.Compute(far) - Vec5<double>::Constant(1000.0)).norm(), 1e-9);
  options.ankle_torque_limit_nm = 0.0;  // Table 2's passive ankle
  options.knee_hip_torque_limit_nm = 200.0;
  const Vec5<double> u = PdController(gait, options).Compute(far);
  EXPECT_EQ(u(0), 0.0);
  for (int i = 1; i < kNumJoints; ++i) EXPECT_EQ(u(i), 200.0);
}

TEST(PdControllerTest, HipPhaseReferenceIsTheGaitsPostureWithTheHipWhereTheRobotsIs) {
  const Gait gait = testing::MakeTestGait();
  PdOptions options = FeedbackOnly();
  options.reference = PdReference::kHipPhase;
  PdController by_hip(gait, options);
  PdController by_time(gait, FeedbackOnly());
  // On the gait at s = 0.37 but with a clock that says 0.1 s since the
  // impact (a step slowed down): the hip phase finds s, the clock does not.
  ControllerInput in = At(gait, 0.37, Vec5<double>::Zero(), Vec5<double>::Zero());
  in.time_since_impact_s = 0.1;
  EXPECT_NEAR(by_hip.Phase(in), 0.37, 1e-4);
  EXPECT_LT(by_hip.Compute(in).norm(), 1.0);  // the sampled hip table's error only
  EXPECT_GT(by_time.Compute(in).norm(), 50.0);
  EXPECT_EQ(by_time.Phase(in), 0.1);
  // The RHC's nearest state: the same table.
  const GaitReference reference(BipedModel(), gait);
  EXPECT_EQ(by_hip.Phase(in),
            reference.NearestTime(BipedModel().Position(Point::kHip, in.q)(0)));
}

TEST(PdControllerTest, PastTheEndHoldsOrExtrapolatesTheFinalMotion) {
  const Gait gait = testing::MakeTestGait();
  const GaitNode& end = gait.nodes.back();
  // The gait's final motion continued for 0.05 s past T.
  ControllerInput in;
  in.time_since_impact_s = gait.T + 0.05;
  in.q = end.q + 0.05 * end.qd;
  in.qd = end.qd;
  PdOptions options = FeedbackOnly();
  options.past_end = PdPastEnd::kExtrapolate;
  PdController extrapolate(gait, options);
  EXPECT_LT(extrapolate.Compute(in).norm(), 1e-9);
  PdOptions unlimited = FeedbackOnly();
  unlimited.ankle_torque_limit_nm = kInf;
  unlimited.knee_hip_torque_limit_nm = kInf;
  PdController hold(gait, unlimited);  // pulls back to q*(N)
  EXPECT_LT((hold.Compute(in) - (-1000.0 * 0.05 * end.qd)).norm(), 1e-9);
  // By hip phase: past the gait's last hip x, s goes on at the final hip speed.
  options.reference = PdReference::kHipPhase;
  PdController by_hip(gait, options);
  const BipedModel model;
  const double hip_speed = model.Velocity(Point::kHip, end.q, end.qd)(0);
  const double ahead = model.Position(Point::kHip, in.q)(0) - model.Position(Point::kHip, end.q)(0);
  ASSERT_GT(ahead, 0.0);
  EXPECT_NEAR(by_hip.Phase(in), gait.T + ahead / hip_speed, 1e-12);
  options.past_end = PdPastEnd::kHold;
  EXPECT_EQ(PdController(gait, options).Phase(in), gait.T);
}

TEST(PdControllerTest, RateSaysWhetherTheSimulatorEvaluatesItContinuously) {
  const Gait gait = testing::MakeTestGait();
  PdOptions options = FeedbackOnly();
  options.rate = PdRate::kSampled;
  EXPECT_FALSE(PdController(gait, options).continuous());
  options.rate = PdRate::kContinuous;
  EXPECT_TRUE(PdController(gait, options).continuous());
}

TEST(PdControllerTest, InvalidOptionsNameTheirField) {
  auto field = [](void (*change)(PdOptions*)) {
    PdOptions options;
    change(&options);
    const std::optional<OptionError> error = options.Validate();
    return error ? error->field : std::string("(valid)");
  };
  EXPECT_EQ(field([](PdOptions*) {}), "(valid)");
  EXPECT_EQ(field([](PdOptions* o) { o->kp = -1.0; }), "kp");
  EXPECT_EQ(field([](PdOptions* o) { o->kd = std::nan(""); }), "kd");
  EXPECT_EQ(field([](PdOptions* o) { o->kp = kInf; }), "kp");
  EXPECT_EQ(field([](PdOptions* o) { o->ankle_torque_limit_nm = -1.0; }),
            "ankle_torque_limit_nm");
  EXPECT_EQ(field([](PdOptions* o) { o->ankle_torque_limit_nm = std::nan(""); }),
            "ankle_torque_limit_nm");
  EXPECT_EQ(field([](PdOptions* o) { o->ankle_torque_limit_nm = kInf; }), "(valid)");
  EXPECT_EQ(field([](PdOptions* o) { o->ankle_torque_limit_nm = 0.0; }), "(valid)");
  EXPECT_EQ(field([](PdOptions* o) { o->knee_hip_torque_limit_nm = 0.0; }),
            "knee_hip_torque_limit_nm");
  EXPECT_EQ(field([](PdOptions* o) { o->knee_hip_torque_limit_nm = kInf; }), "(valid)");
}

TEST(PdControllerTest, SummaryRecordsEveryOption) {
  const Gait gait = testing::MakeTestGait();
  PdOptions options;
  options.rate = PdRate::kContinuous;
  options.ankle_torque_limit_nm = kInf;
  options.knee_hip_torque_limit_nm = 500.0;
  options.feedforward = false;
  options.reference = PdReference::kHipPhase;
  options.past_end = PdPastEnd::kExtrapolate;
  PdController pd(gait, options);
  JsonWriter json;
  json.BeginObject();
  pd.WriteSummaryFields(&json);
  json.EndObject();
  const nlohmann::json summary = nlohmann::json::parse(json.str());
  EXPECT_EQ(summary.at("pd_kp").get<double>(), 1000.0);
  EXPECT_EQ(summary.at("pd_kd").get<double>(), 10.0);
  EXPECT_EQ(summary.at("pd_rate").get<std::string>(), "continuous");
  EXPECT_TRUE(summary.at("pd_ankle_torque_limit_nm").is_null());  // none
  EXPECT_EQ(summary.at("pd_knee_hip_torque_limit_nm").get<double>(), 500.0);
  EXPECT_FALSE(summary.at("pd_feedforward").get<bool>());
  EXPECT_EQ(summary.at("pd_reference").get<std::string>(), "hip_x");
  EXPECT_EQ(summary.at("pd_past_end").get<std::string>(), "extrapolate");
  EXPECT_EQ(summary.at("pd_saturated_calls").get<double>(), 0.0);
}

}  // namespace
}  // namespace biped
