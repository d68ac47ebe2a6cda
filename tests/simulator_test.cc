// Tests of the hybrid simulator (eq. 5-6) against the physics it must obey,
// checked by code that does not share its integration: energy conservation
// without torques, the impact event re-found by an independent fine RK4, the
// RK4 error when the step is halved, the velocity change of a short push
// J M^-1 J^T I, and the bookkeeping (control grid, torque integral, falls).
#include <cmath>
#include <limits>
#include <random>

#include "biped/bounds.h"
#include "biped/io.h"
#include "biped/model.h"
#include "biped/pd_controller.h"
#include "biped/simulator.h"
#include "gtest/gtest.h"
#include "test_gait.h"

namespace biped {
namespace {

// u = 0: the passive robot.
class ZeroTorqueController : public Controller {
 public:
  std::string name() const override { return "zero"; }
  Vec5<double> Compute(const ControllerInput&) override { return Vec5<double>::Zero(); }
};

// Returns NaN torques from its n-th call on.
class NanController : public Controller {
 public:
  explicit NanController(int first_bad_call) : first_bad_call_(first_bad_call) {}
  std::string name() const override { return "nan"; }
  Vec5<double> Compute(const ControllerInput&) override {
    return calls_++ < first_bad_call_ ? Vec5<double>::Zero()
                                      : Vec5<double>::Constant(std::nan(""));
  }

 private:
  int first_bad_call_;
  int calls_ = 0;
};

double TotalEnergy(const BipedModel& model, const Vec5<double>& q, const Vec5<double>& qd) {
  return model.KineticEnergy(q, qd) + model.PotentialEnergy(q);
}

// Fall criteria that let a passive or pushed robot move freely, for tests
// of the dynamics alone.
FallCriteria Permissive() {
  FallCriteria c;
  c.contact = ContactModel::kPinned;
  c.min_hip_height_m = 1e-3;
  c.joint_limit_margin_rad = 10.0;
  c.scuff_depth_m = 1.0;
  return c;
}

// A state a little before the test gait's impact: the swing foot 2.3 cm up
// and moving down.  The passive robot strikes the ground at ~0.07 s and
// again at ~0.21 s, and a knee reaches the ground at ~0.4 s.
InitialState NearImpact(const Gait& gait) {
  const GaitNode& node = gait.nodes[gait.N - 4];
  InitialState start;
  start.state = {node.q, node.qd};
  return start;
}

// The gait's post-impact state, left leg in stance.
InitialState OnTheGait(const Gait& gait) {
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  return start;
}

// The PD sampled on the control grid, with the gait's feedforward: its torque
// is held between rows.
PdOptions SampledPd() {
  PdOptions options;
  options.rate = PdRate::kSampled;
  options.feedforward = true;
  return options;
}

// --- The right-hand side ----------------------------------------------------------
TEST(SimulatorTest, RightHandSideIsTheModelsForwardDynamics) {
  const BipedModel model(ModelParameters().WithTorsoMassScale(1.3));
  const StateBounds bounds;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    Vec5<double> q, qd, u;
    for (int i = 0; i < kNumJoints; ++i) {
      q(i) = bounds.q_min(i) + (bounds.q_max(i) - bounds.q_min(i)) * unit(rng);
      qd(i) = -5.0 + 10.0 * unit(rng);
      u(i) = -200.0 + 400.0 * unit(rng);
    }
    const Vec2<double> force(trial % 2 == 0 ? 0.0 : 4000.0, trial % 3 == 0 ? 0.0 : -50.0);
    const Vec5<double> expected = model.ForwardDynamics(q, qd, u, force);
    const Vec5<double> got = internal::SimulatorForwardDynamics(model, q, qd, u, force);
    EXPECT_LT((got - expected).norm(), 1e-11 * (1.0 + expected.norm()))
        << got.transpose() << "\nvs " << expected.transpose();
  }
}

TEST(SimulatorTest, SolveIsExactOnAKnownSystem) {
  // M = B^T B + I is symmetric positive definite; x is chosen, b = M x.
  std::mt19937 rng(4);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 100; ++trial) {
    Mat5<double> b;
    Vec5<double> x;
    for (int i = 0; i < 25; ++i) b(i) = normal(rng);
    for (int i = 0; i < 5; ++i) x(i) = normal(rng);
    const Mat5<double> m = b.transpose() * b + Mat5<double>::Identity();
    EXPECT_LT((internal::SolveSymmetricPositiveDefinite(m, m * x) - x).norm(),
              1e-10 * x.norm());
  }
  // Not positive definite: the result must not look like a valid answer.
  Mat5<double> m = Mat5<double>::Identity();
  m(2, 2) = -1.0;
  m(3, 3) = 0.0;
  EXPECT_FALSE(internal::SolveSymmetricPositiveDefinite(m, Vec5<double>::Ones()).allFinite());
}

// --- Passive motion ----------------------------------------------------------------
class PassiveMotionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SimulationOptions options;
    options.duration_s = 0.35;
    options.fall = Permissive();
    ZeroTorqueController zero;
    result_ = Simulate(options, NearImpact(gait_), std::nullopt, &zero);
  }
  const BipedModel model_;
  const Gait gait_ = testing::MakeTestGait();
  SimulationResult result_;
};

TEST_F(PassiveMotionTest, ConservesEnergyBetweenImpactsAndLosesItAtThem) {
  ASSERT_FALSE(result_.fell) << result_.fall_detail;
  ASSERT_GE(result_.impacts.size(), 1u);
  // Rows between two impacts share one energy.
  int compared = 0;
  for (size_t i = 1; i < result_.rows.size(); ++i) {
    const TimeSeriesRow& a = result_.rows[i - 1];
    const TimeSeriesRow& b = result_.rows[i];
    const double ea = TotalEnergy(model_, a.q, a.qd), eb = TotalEnergy(model_, b.q, b.qd);
    if (a.steps == b.steps) {
      EXPECT_NEAR(eb, ea, 1e-9 * std::abs(ea)) << "t = " << a.t << " .. " << b.t;
      ++compared;
    } else {
      // Across an impact: kinetic energy is lost, potential energy is the
      // same (positions do not jump, the ground is the same height).
      EXPECT_LT(eb, ea) << "impact between t = " << a.t << " and " << b.t;
    }
  }
  EXPECT_GT(compared, 25);
  for (const ImpactRecord& impact : result_.impacts) {
    EXPECT_NEAR(model_.PotentialEnergy(impact.plus.q), model_.PotentialEnergy(impact.minus.q),
                1e-9);
    EXPECT_LT(model_.KineticEnergy(impact.plus.q, impact.plus.qd),
              model_.KineticEnergy(impact.minus.q, impact.minus.qd));
  }
}

// Integrates u = 0 by RK4 with a step of its own, independently of the
// simulator's step and of its event location.
RobotState FineRk4(const BipedModel& model, RobotState x, double duration, int steps) {
  const double h = duration / steps;
  const Vec5<double> u = Vec5<double>::Zero();
  const Vec2<double> f(0.0, 0.0);
  auto accel = [&](const Vec5<double>& q, const Vec5<double>& qd) {
    return model.ForwardDynamics(q, qd, u, f);
  };
  for (int s = 0; s < steps; ++s) {
    const Vec5<double> a1 = accel(x.q, x.qd);
    const Vec5<double> v2 = x.qd + 0.5 * h * a1;
    const Vec5<double> a2 = accel(x.q + 0.5 * h * x.qd, v2);
    const Vec5<double> v3 = x.qd + 0.5 * h * a2;
    const Vec5<double> a3 = accel(x.q + 0.5 * h * v2, v3);
    const Vec5<double> v4 = x.qd + h * a3;
    const Vec5<double> a4 = accel(x.q + h * v3, v4);
    x.q += h / 6.0 * (x.qd + 2 * v2 + 2 * v3 + v4);
    x.qd += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
  }
  return x;
}

TEST_F(PassiveMotionTest, LocatesTheImpactToBetterThanANanosecond) {
  ASSERT_GE(result_.impacts.size(), 1u);
  const ImpactRecord& impact = result_.impacts.front();
  // At the located event the swing foot is on the ground and moving down.
  EXPECT_LT(std::abs(impact.swing_foot_height_m), 1e-12);
  EXPECT_LT(impact.swing_foot_vy_mps, -0.1);
  // Re-integrate from the last row before it with a 20x finer step.
  const TimeSeriesRow* before = nullptr;
  for (const TimeSeriesRow& row : result_.rows) {
    if (row.t < impact.t && row.steps == 0) before = &row;
  }
  ASSERT_NE(before, nullptr);
  const double span = impact.t - before->t;
  ASSERT_GT(span, 0.0);
  const RobotState fine = FineRk4(model_, {before->q, before->qd}, span, 200);
  // Same state (the simulator's 1 ms RK4 error is ~1e-12 here)...
  EXPECT_LT((fine.q - impact.minus.q).norm(), 1e-9);
  EXPECT_LT((fine.qd - impact.minus.qd).norm(), 1e-8);
  // ... and the foot is on the ground there: the event time is off by
  // |p2v| / |p2v_dot|.
  const double height = model_.Position(Point::kSwingFoot, fine.q)(1);
  EXPECT_LT(std::abs(height) / std::abs(impact.swing_foot_vy_mps), 1e-9)
      << "height " << height;
  // The row at the impact time holds the impact map's post-impact state.
  const ImpactResult<double> expected = model_.Impact(impact.minus.q, impact.minus.qd);
  bool found = false;
  for (const TimeSeriesRow& row : result_.rows) {
    if (row.t == impact.t && row.steps == 1) {
      found = true;
      EXPECT_EQ(row.q, expected.q_plus);
      EXPECT_EQ(row.qd, expected.qd_plus);
      EXPECT_FALSE(row.left_leg_in_stance);  // the right leg took over
      EXPECT_NEAR(row.stance_foot_x, impact.step_length_m, 1e-15);
    }
  }
  EXPECT_TRUE(found);
}

TEST_F(PassiveMotionTest, WorldHipPositionIsContinuousAcrossTheImpact) {
  ASSERT_GE(result_.impacts.size(), 1u);
  const ImpactRecord& impact = result_.impacts.front();
  const double hip_before = model_.Position(Point::kHip, impact.minus.q)(0);
  const double hip_after =
      impact.step_length_m + model_.Position(Point::kHip, impact.plus.q)(0);
  EXPECT_NEAR(hip_after, hip_before, 1e-12);
}

// --- RK4 convergence ---------------------------------------------------------------
// For the sampled PD (torque held over each step) and the continuous one
// (the law at every stage) alike.
TEST(SimulatorTest, HalvingTheStepChangesTheStateAfterOneSecondByLessThan1e6) {
  const Gait gait = testing::MakeTestGait();
  const InitialState start = OnTheGait(gait);
  for (const PdRate rate : {PdRate::kSampled, PdRate::kContinuous}) {
    PdOptions pd_options = SampledPd();
    pd_options.rate = rate;
    auto run = [&](double step) {
      SimulationOptions options;
      options.duration_s = 1.0;
      options.integration_step_s = step;
      PdController pd(gait, pd_options);
      return Simulate(options, start, std::nullopt, &pd);
    };
    const SimulationResult coarse = run(1e-3), fine = run(5e-4);
    ASSERT_FALSE(coarse.fell) << coarse.fall_detail;
    ASSERT_FALSE(fine.fell) << fine.fall_detail;
    // One impact inside the second: the event location converges too.
    ASSERT_EQ(coarse.steps, 1);
    ASSERT_EQ(fine.steps, 1);
    EXPECT_LT(std::abs(coarse.impacts[0].t - fine.impacts[0].t), 1e-6) << PdRateName(rate);
    const TimeSeriesRow& a = coarse.rows.back();
    const TimeSeriesRow& b = fine.rows.back();
    ASSERT_EQ(a.t, 1.0);
    ASSERT_EQ(b.t, 1.0);
    const double change =
        std::max((a.q - b.q).cwiseAbs().maxCoeff(), (a.qd - b.qd).cwiseAbs().maxCoeff());
    EXPECT_LT(change, 1e-6) << PdRateName(rate);
    EXPECT_NEAR(coarse.sum_sq_torque, fine.sum_sq_torque, 1e-6 * fine.sum_sq_torque)
        << PdRateName(rate);
    RecordProperty(std::string("state_change_at_1s_") + PdRateName(rate), FormatDouble(change));
  }
}

// --- The push --------------------------------------------------------------------------
// With the stance foot pinned, a short push I at the hip changes the hip's
// velocity by J M^-1 J^T I (the inverse of the effective mass at the hip),
// not by I / m_total: the legs and torso turn about the ankle.  The finite
// push (10 ms) adds errors of first order in its length (the posture and
// the rates change while it acts), so a 10x shorter push must be ~10x closer.
TEST(SimulatorTest, PushChangesTheHipVelocityByTheInverseEffectiveMass) {
  const Gait gait = testing::MakeTestGait();
  const BipedModel model;
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  constexpr double kImpulse = 40.0;
  constexpr double kPushAt = 0.05;
  auto hip_velocity_change = [&](double push_length, double* predicted) {
    SimulationOptions options;
    options.fall = Permissive();
    options.control_period_s = push_length;  // rows at both ends of the push
    options.impulse_time_s = kPushAt;
    options.impulse_duration_s = push_length;
    options.duration_s = kPushAt + push_length;
    ZeroTorqueController zero;
    options.impulse_ns = kImpulse;
    const SimulationResult pushed = Simulate(options, start, std::nullopt, &zero);
    options.impulse_ns = 0.0;
    const SimulationResult free = Simulate(options, start, std::nullopt, &zero);
    EXPECT_FALSE(pushed.fell);
    EXPECT_EQ(pushed.steps, 0);
    const TimeSeriesRow& at_push = free.rows.end()[-2];
    EXPECT_NEAR(at_push.t, kPushAt, 1e-12);
    const Mat25<double> j = model.Jacobian(Point::kHip, at_push.q);
    const Mat5<double> m = model.MassMatrix(at_push.q);
    *predicted = (j * m.llt().solve(j.transpose()))(0, 0) * kImpulse;
    return pushed.rows.back().hip_vx - free.rows.back().hip_vx;
  };
  double predicted_10ms, predicted_1ms;
  const double change_10ms = hip_velocity_change(0.01, &predicted_10ms);
  const double change_1ms = hip_velocity_change(0.001, &predicted_1ms);
  // Far from what a free body would get.
  const double total_mass = model.total_mass_kg();
  EXPECT_GT(predicted_10ms, 2.0 * kImpulse / total_mass);
  const double error_10ms = std::abs(change_10ms - predicted_10ms);
  const double error_1ms = std::abs(change_1ms - predicted_1ms);
  EXPECT_LT(error_10ms, 0.1 * predicted_10ms)
      << "change " << change_10ms << " predicted " << predicted_10ms;
  EXPECT_LT(error_1ms, 0.2 * error_10ms) << "10 ms: " << error_10ms << ", 1 ms: " << error_1ms;
  RecordProperty("hip_dv_predicted", FormatDouble(predicted_10ms));
  RecordProperty("hip_dv_10ms_push", FormatDouble(change_10ms));
  RecordProperty("hip_dv_1ms_push", FormatDouble(change_1ms));
}

// --- Bookkeeping ---------------------------------------------------------------------
TEST(SimulatorTest, RowsAreOnTheControlGridPlusImpactsAndTheEnd) {
  const Gait gait = testing::MakeTestGait();
  PdOptions gains;
  gains.feedforward = true;
  PdController pd(gait, gains);
  SimulationOptions options;
  options.duration_s = 2.0;
  options.control_period_s = 0.015;  // 2.0 is not on this grid
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  const SimulationResult r = Simulate(options, start, std::nullopt, &pd);
  ASSERT_FALSE(r.fell) << r.fall_detail;
  ASSERT_GE(r.steps, 2);
  size_t next_impact = 0;
  long k = 0;
  for (size_t i = 0; i + 1 < r.rows.size(); ++i) {
    const TimeSeriesRow& row = r.rows[i];
    if (next_impact < r.impacts.size() && row.t == r.impacts[next_impact].t) {
      ++next_impact;
      continue;
    }
    EXPECT_EQ(row.t, k * 0.015) << "row " << i;  // k times the period, exactly
    ++k;
  }
  EXPECT_EQ(next_impact, r.impacts.size());
  EXPECT_EQ(k, 134);  // 0, 0.015, ..., 1.995
  EXPECT_EQ(r.rows.back().t, 2.0);
  EXPECT_EQ(r.duration_s, 2.0);
  EXPECT_EQ(r.solve_us.size(), r.rows.size() - 1);  // the last row is no call
}

TEST(SimulatorTest, SumSqTorqueIsTheIntegralOfTheHeldTorque) {
  const Gait gait = testing::MakeTestGait();
  PdController pd(gait, SampledPd());
  SimulationOptions options;
  options.duration_s = 1.5;
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  const SimulationResult r = Simulate(options, start, std::nullopt, &pd);
  double integral = 0.0;
  for (size_t i = 0; i + 1 < r.rows.size(); ++i) {
    integral += r.rows[i].u.squaredNorm() * (r.rows[i + 1].t - r.rows[i].t);
  }
  EXPECT_GT(integral, 100.0);
  EXPECT_NEAR(r.sum_sq_torque, integral, 1e-9 * integral);
}

TEST(SimulatorTest, PushForceAveragesToTheImpulseOverRows) {
  // A push that starts and ends between rows.
  const Gait gait = testing::MakeTestGait();
  PdOptions gains;
  gains.feedforward = true;
  PdController pd(gait, gains);
  SimulationOptions options;
  options.duration_s = 0.5;
  options.impulse_ns = 5.0;
  options.impulse_time_s = 0.2037;
  options.fall = Permissive();
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  const SimulationResult r = Simulate(options, start, std::nullopt, &pd);
  double impulse = 0.0;
  for (size_t i = 0; i + 1 < r.rows.size(); ++i) {
    impulse += r.rows[i].fx_ext * (r.rows[i + 1].t - r.rows[i].t);
  }
  EXPECT_NEAR(impulse, 5.0, 1e-12);
}

TEST(SimulatorTest, PoincareErrorIsTheDistanceToTheReference) {
  const Gait gait = testing::MakeTestGait();
  SimulationOptions options;
  options.duration_s = 0.3;
  options.fall = Permissive();
  ZeroTorqueController zero;
  const RobotState reference{gait.nodes.front().q, gait.nodes.front().qd};
  const SimulationResult r = Simulate(options, NearImpact(gait), reference, &zero);
  ASSERT_GE(r.impacts.size(), 1u);
  const ImpactRecord& impact = r.impacts[0];
  const double expected = std::sqrt((impact.plus.q - reference.q).squaredNorm() +
                                    (impact.plus.qd - reference.qd).squaredNorm());
  EXPECT_GT(expected, 0.0);
  EXPECT_DOUBLE_EQ(impact.poincare_error, expected);
}

// --- The PD servo on a gait it can follow ----------------------------------------
// On the perfect model, from the gait, no push, a stiff PD with the gait's
// torque as feedforward at the servo rate (1 kHz) stays on an exactly
// periodic and dynamically exact gait: every post-impact state is close to
// the gait's, and the distance does not grow.  (On the 10 ms grid the same
// servo drifts: 0.17 after the first step, 0.32 after the seventh, because a
// Kp of 1000 sampled at 100 Hz is near the stability limit of the swing
// calf.  And data/gait_vd0.5.csv, whose last two intervals are not smooth,
// it does not follow at all; see README.)
TEST(SimulatorTest, PdWithFeedforwardAtServoRateStaysOnAnExactGait) {
  const Gait gait = testing::MakeTestGait();
  PdController pd(gait, SampledPd());
  SimulationOptions options;  // 6 s
  options.control_period_s = 1e-3;
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  const RobotState reference = start.state;
  const SimulationResult r = Simulate(options, start, reference, &pd);
  ASSERT_FALSE(r.fell) << FallReasonName(r.fall_reason) << ": " << r.fall_detail;
  // One step per T.
  EXPECT_EQ(r.steps, static_cast<int>(options.duration_s / gait.T));
  ASSERT_GE(r.impacts.size(), 6u);
  double largest = 0.0;
  for (const ImpactRecord& impact : r.impacts) largest = std::max(largest, impact.poincare_error);
  EXPECT_LT(largest, 0.05);
  EXPECT_LT(r.impacts.back().poincare_error, 1.5 * r.impacts.front().poincare_error);
  // Walking at the gait's speed: step length / T.
  const double gait_speed =
      BipedModel().Position(Point::kSwingFoot, gait.nodes.back().q)(0) / gait.T;
  EXPECT_NEAR(r.mean_speed_last_2s, gait_speed, 0.05 * gait_speed);
}

// --- A continuous controller --------------------------------------------------------
// The continuous PD is the sampled PD's limit as the period goes to zero: the
// zero-order hold's error is of first order in the period, so halving it
// halves the distance to the continuous run (the RK4 error, ~1e-9 at 1 ms,
// is far below it).
TEST(SimulatorTest, ContinuousPdIsTheLimitOfEverFasterSampling) {
  const Gait gait = testing::MakeTestGait();
  const InitialState start = OnTheGait(gait);
  auto run = [&](PdRate rate, double period_s) {
    PdOptions pd_options = SampledPd();
    pd_options.rate = rate;
    PdController pd(gait, pd_options);
    SimulationOptions options;
    options.duration_s = 1.0;
    options.control_period_s = period_s;
    return Simulate(options, start, std::nullopt, &pd);
  };
  const SimulationResult continuous = run(PdRate::kContinuous, 0.01);
  ASSERT_FALSE(continuous.fell) << continuous.fall_detail;
  ASSERT_EQ(continuous.steps, 1);
  std::vector<double> distance;
  for (const double period : {2e-3, 1e-3, 5e-4, 2.5e-4}) {
    const SimulationResult sampled = run(PdRate::kSampled, period);
    ASSERT_FALSE(sampled.fell) << sampled.fall_detail;
    ASSERT_EQ(sampled.steps, 1);
    const TimeSeriesRow& a = sampled.rows.back();
    const TimeSeriesRow& b = continuous.rows.back();
    ASSERT_EQ(a.t, b.t);
    distance.push_back(
        std::max((a.q - b.q).cwiseAbs().maxCoeff(), (a.qd - b.qd).cwiseAbs().maxCoeff()));
    // The torque integral converges too (its error is also of first order).
    EXPECT_NEAR(sampled.sum_sq_torque, continuous.sum_sq_torque,
                40.0 * period * continuous.sum_sq_torque)
        << period;
  }
  for (size_t k = 1; k < distance.size(); ++k) {
    EXPECT_GT(distance[k - 1] / distance[k], 1.6) << k;
    EXPECT_LT(distance[k - 1] / distance[k], 2.5) << k;
  }
  RecordProperty("distance_at_0.25ms", FormatDouble(distance.back()));
}

// A continuous controller's row holds its torque at the row's state, and only
// the rows' calls are timed.
TEST(SimulatorTest, ContinuousPdRowsHaveTheLawAtTheirState) {
  const Gait gait = testing::MakeTestGait();
  PdOptions pd_options = SampledPd();
  pd_options.rate = PdRate::kContinuous;
  PdController pd(gait, pd_options);
  SimulationOptions options;
  options.duration_s = 1.0;
  const InitialState start = OnTheGait(gait);
  const SimulationResult r = Simulate(options, start, std::nullopt, &pd);
  ASSERT_FALSE(r.fell) << r.fall_detail;
  PdController law(gait, pd_options);
  for (size_t i = 0; i + 1 < r.rows.size(); i += 17) {
    const TimeSeriesRow& row = r.rows[i];
    ControllerInput in;
    in.t = row.t;
    in.time_since_impact_s = row.t - (row.steps > 0 ? r.impacts[row.steps - 1].t : 0.0);
    in.q = row.q;
    in.qd = row.qd;
    EXPECT_LT((law.Compute(in) - row.u).norm(), 1e-9) << "row " << i;
  }
  EXPECT_EQ(r.solve_us.size(), r.rows.size() - 1);
}

// --- The centre of mass ----------------------------------------------------------------
// The time series' centre of mass against one built here from the joints'
// positions and Table 1's lcm (docs/conventions.md §3), and its velocity
// against a central difference of that along qd.  With torso x1.5 the
// simulated robot's masses count.
TEST(SimulatorTest, CentreOfMassIsTheLinksMassWeightedMean) {
  const Gait gait = testing::MakeTestGait();
  PdController pd(gait, SampledPd());
  SimulationOptions options;
  options.duration_s = 1.2;
  options.torso_mass_scale = 1.5;
  options.fall = Permissive();
  const InitialState start = OnTheGait(gait);
  const SimulationResult r = Simulate(options, start, std::nullopt, &pd);
  ASSERT_GE(r.steps, 1);
  const ModelParameters p = ModelParameters().WithTorsoMassScale(1.5);
  const BipedModel model(p);
  auto com = [&](const Vec5<double>& q) {
    const Vec2<double> knee = model.Position(Point::kStanceKnee, q);
    const Vec2<double> hip = model.Position(Point::kHip, q);
    const Vec2<double> top = model.Position(Point::kTorsoTop, q);
    const Vec2<double> swing_knee = model.Position(Point::kSwingKnee, q);
    const Vec2<double> foot = model.Position(Point::kSwingFoot, q);
    auto along = [](const Vec2<double>& from, const Vec2<double>& to, double d, double length) {
      return Vec2<double>(from + (to - from) * d / length);
    };
    const Vec2<double> sum =
        p.calf.mass_kg * along(knee, Vec2<double>::Zero(), p.calf.com_from_proximal_m,
                               p.calf.length_m) +
        p.thigh.mass_kg * along(hip, knee, p.thigh.com_from_proximal_m, p.thigh.length_m) +
        p.torso.mass_kg * along(hip, top, p.torso.com_from_proximal_m, p.torso.length_m) +
        p.thigh.mass_kg * along(hip, swing_knee, p.thigh.com_from_proximal_m, p.thigh.length_m) +
        p.calf.mass_kg * along(swing_knee, foot, p.calf.com_from_proximal_m, p.calf.length_m);
    return Vec2<double>(sum / (2 * p.calf.mass_kg + 2 * p.thigh.mass_kg + p.torso.mass_kg));
  };
  const double eps = 1e-6;
  for (size_t i = 0; i < r.rows.size(); i += 7) {
    const TimeSeriesRow& row = r.rows[i];
    const Vec2<double> c = com(row.q);
    EXPECT_NEAR(row.com_x_rel, c(0), 1e-12) << "row " << i;
    EXPECT_NEAR(row.com_y, c(1), 1e-12) << "row " << i;
    EXPECT_NEAR(row.com_x, row.stance_foot_x + row.com_x_rel, 1e-12) << "row " << i;
    const Vec2<double> v = (com(row.q + eps * row.qd) - com(row.q - eps * row.qd)) / (2 * eps);
    EXPECT_NEAR(row.com_vx, v(0), 1e-7) << "row " << i;
    EXPECT_NEAR(row.com_vy, v(1), 1e-7) << "row " << i;
  }
}

// --- Falls ---------------------------------------------------------------------------------
TEST(SimulatorTest, PassiveRobotFallsAndTheRunStopsThere) {
  const Gait gait = testing::MakeTestGait();
  ZeroTorqueController zero;
  SimulationOptions options;
  options.fall.friction_mu = std::numeric_limits<double>::infinity();
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  const SimulationResult r = Simulate(options, start, std::nullopt, &zero);
  ASSERT_TRUE(r.fell);
  EXPECT_NE(r.fall_reason, FallReason::kNan);
  EXPECT_LT(r.fall_time_s, options.duration_s);
  EXPECT_EQ(r.duration_s, r.fall_time_s);
  EXPECT_EQ(r.rows.back().t, r.fall_time_s);
  for (const TimeSeriesRow& row : r.rows) {
    EXPECT_TRUE(row.q.allFinite() && row.qd.allFinite());
  }
}

TEST(SimulatorTest, NonFiniteTorqueStopsTheRunBeforeIntegrating) {
  const Gait gait = testing::MakeTestGait();
  NanController nan_after_three(3);
  SimulationOptions options;
  options.fall = Permissive();
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  const SimulationResult r = Simulate(options, start, std::nullopt, &nan_after_three);
  ASSERT_TRUE(r.fell);
  EXPECT_EQ(r.fall_reason, FallReason::kNan);
  EXPECT_DOUBLE_EQ(r.fall_time_s, 0.03);
  EXPECT_EQ(r.rows.size(), 4u);
  EXPECT_TRUE(r.rows.back().q.allFinite());
  EXPECT_TRUE(std::isfinite(r.sum_sq_torque));
}

TEST(SimulatorTest, SwingFootBelowTheGroundBeforeArmingIsScuffing) {
  // From rest both feet touch; tipping the stance leg forward lowers the hip
  // and pushes the hanging swing foot into the ground.
  ZeroTorqueController zero;
  SimulationOptions options;
  InitialState start;
  start.state.qd(0) = 0.5;
  const SimulationResult r = Simulate(options, start, std::nullopt, &zero);
  ASSERT_TRUE(r.fell);
  EXPECT_EQ(r.fall_reason, FallReason::kScuffing) << r.fall_detail;
  EXPECT_EQ(r.steps, 0);  // no impact: the event was never armed
}

TEST(SimulatorTest, PinnedContactRecordsWhatUnilateralContactCallsAFall) {
  // A 40 N*s push on the test gait: the pinned foot has to be pulled down
  // (under the sampled PD, whose torque is held through the push; the
  // continuous one, on this gait and at this phase, keeps f1v > 0).
  const Gait gait = testing::MakeTestGait();
  const PdOptions gains = SampledPd();
  SimulationOptions options;
  options.duration_s = 0.3;
  options.impulse_ns = 40.0;
  options.impulse_time_s = 0.1;
  options.fall.friction_mu = std::numeric_limits<double>::infinity();
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  PdController pd_unilateral(gait, gains);
  const SimulationResult unilateral = Simulate(options, start, std::nullopt, &pd_unilateral);
  options.fall.contact = ContactModel::kPinned;
  PdController pd_pinned(gait, gains);
  const SimulationResult pinned = Simulate(options, start, std::nullopt, &pd_pinned);
  ASSERT_TRUE(unilateral.fell);
  EXPECT_EQ(unilateral.fall_reason, FallReason::kStanceFootLiftOff);
  EXPECT_GE(unilateral.fall_time_s, 0.1);
  EXPECT_LE(unilateral.fall_time_s, 0.11);
  EXPECT_FALSE(pinned.fell && pinned.fall_time_s <= unilateral.fall_time_s);
  EXPECT_LT(pinned.min_f1v, 0.0);
  EXPECT_EQ(pinned.first_pull_time_s, unilateral.fall_time_s);
  EXPECT_GT(pinned.pull_time_s, 0.0);
}

TEST(SimulatorTest, SummarizeUsesNearestRanks) {
  std::vector<double> samples;
  for (int i = 100; i >= 1; --i) samples.push_back(i);
  const SampleSummary s = Summarize(samples);
  EXPECT_EQ(s.median, 50.0);
  EXPECT_EQ(s.p99, 99.0);
  EXPECT_EQ(s.max, 100.0);
  EXPECT_TRUE(std::isnan(Summarize({}).median));
}

TEST(SimulatorTest, InvalidOptionsNameTheirField) {
  SimulationOptions o;
  o.integration_step_s = 2e-3;
  ASSERT_TRUE(ValidateOptions(o).has_value());
  EXPECT_EQ(ValidateOptions(o)->field, "integration_step_s");
  o = SimulationOptions();
  o.duration_s = 0.0;
  EXPECT_EQ(ValidateOptions(o)->field, "duration_s");
  o = SimulationOptions();
  o.fall.friction_mu = 0.0;
  EXPECT_EQ(ValidateOptions(o)->field, "friction_mu");
  o.fall.friction_mu = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(ValidateOptions(o).has_value());
}

// A scuffing fall right after an impact whose old stance foot moved down
// (the impact map's lift-off assumption failed) says so in its detail.  The
// state: the swing foot 0.1 mm above the ground and coming down, the swing
// leg swinging back (found by scanning BipedModel::Impact over states; the
// impact's impulse pulls, so the foot is pinned).
TEST(SimulatorTest, ScuffingAfterAnImpactWithoutLiftOffSaysSo) {
  const BipedModel model;
  const ModelParameters& p = model.parameters();
  const double lc = p.calf.length_m, lt = p.thigh.length_m, height = 1e-4;
  Vec5<double> q(0.122, -0.09, 0.009, -0.08, 0.0);
  const Vec5<double> theta = BipedModel::AbsoluteAngles(q);
  // p2v = lc cos th1 + lt cos th2 - lt cos th4 - lc cos th5 (docs/conventions.md).
  const double theta5 =
      std::acos((lc * std::cos(theta(0)) + lt * std::cos(theta(1)) - lt * std::cos(theta(3)) -
                 height) / lc);
  q(4) = theta5 - theta(3);
  InitialState start;
  start.state.q = q;
  start.state.qd << 1.51, -1.73, -0.65, -2.77, -2.17;
  ASSERT_NEAR(model.Position(Point::kSwingFoot, q)(1), height, 1e-12);
  ASSERT_LT(model.Velocity(Point::kSwingFoot, q, start.state.qd)(1), 0.0);
  SimulationOptions options;
  options.duration_s = 0.2;
  options.fall.contact = ContactModel::kPinned;
  options.fall.arming_height_m = height / 2;  // armed at once
  ZeroTorqueController zero;
  const SimulationResult r = Simulate(options, start, std::nullopt, &zero);
  ASSERT_FALSE(r.impacts.empty()) << FallReasonName(r.fall_reason) << " " << r.fall_detail;
  const ImpactRecord& impact = r.impacts.front();
  // The model's own impact map on the recorded pre-impact state agrees.
  const ImpactResult<double> expected = model.Impact(impact.minus.q, impact.minus.qd);
  EXPECT_DOUBLE_EQ(impact.old_stance_foot_velocity(1), expected.old_stance_foot_velocity(1));
  ASSERT_LT(impact.old_stance_foot_velocity(1), 0.0);
  ASSERT_TRUE(r.fell);
  EXPECT_EQ(r.fall_reason, FallReason::kScuffing) << r.fall_detail;
  EXPECT_NE(r.fall_detail.find("no lift-off"), std::string::npos) << r.fall_detail;
  EXPECT_LT(r.fall_time_s - impact.t, 0.05);
}

}  // namespace
}  // namespace biped
