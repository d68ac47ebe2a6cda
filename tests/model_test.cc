// Tests of the biped model against computations that do not share its code:
// a chain-walking forward kinematics written here from the joint positions
// (not from the model's coefficient table), automatic differentiation of it
// for velocities, numerical derivatives of M for the Christoffel form, and
// conservation laws (energy, angular momentum, Newton's law for the ground
// reaction).
#include <cmath>
#include <random>

#include "biped/bounds.h"
#include "biped/model.h"
#include "Eigen/Eigenvalues"
#include "ceres/jet.h"
#include "gtest/gtest.h"

namespace biped {
namespace {

// --- An independent forward kinematics -------------------------------------
// Joints found by walking the chain, centres of mass placed on the segment
// between two joints at lcm from the joint nearer the hip.
template <typename T>
struct Body {
  Vec2<T> com[kNumJoints];
  // Each link's joint nearer the hip and its other end, for its direction.
  Vec2<T> from[kNumJoints];
  Vec2<T> to[kNumJoints];
  Vec2<T> knee, hip, top, swing_knee, swing_foot;
};

template <typename T>
Vec2<T> Unit(const T& angle) {
  using std::cos;
  using std::sin;
  return Vec2<T>(sin(angle), cos(angle));
}

template <typename T>
Body<T> WalkChain(const ModelParameters& p, const Vec5<T>& q) {
  T theta[kNumJoints];
  T sum(0.0);
  for (int i = 0; i < kNumJoints; ++i) theta[i] = sum = sum + q(i);
  const Vec2<T> ankle(T(0.0), T(0.0));
  Body<T> b;
  b.knee = ankle + p.calf.length_m * Unit(theta[0]);
  b.hip = b.knee + p.thigh.length_m * Unit(theta[1]);
  b.top = b.hip + p.torso.length_m * Unit(theta[2]);
  b.swing_knee = b.hip - p.thigh.length_m * Unit(theta[3]);
  b.swing_foot = b.swing_knee - p.calf.length_m * Unit(theta[4]);
  auto along = [](const Vec2<T>& a, const Vec2<T>& z, double fraction) {
    return Vec2<T>(a + fraction * (z - a));
  };
  const double fc = p.calf.com_from_proximal_m / p.calf.length_m;
  const double ft = p.thigh.com_from_proximal_m / p.thigh.length_m;
  const double fT = p.torso.com_from_proximal_m / p.torso.length_m;
  // Link k: (joint nearer the hip, far end).
  b.from[0] = b.knee, b.to[0] = ankle;
  b.from[1] = b.hip, b.to[1] = b.knee;
  b.from[2] = b.hip, b.to[2] = b.top;
  b.from[3] = b.hip, b.to[3] = b.swing_knee;
  b.from[4] = b.swing_knee, b.to[4] = b.swing_foot;
  const double f[kNumJoints] = {fc, ft, fT, ft, fc};
  for (int k = 0; k < kNumJoints; ++k) b.com[k] = along(b.from[k], b.to[k], f[k]);
  return b;
}

double LinkMass(const ModelParameters& p, int k) {
  return k == 2 ? p.torso.mass_kg : (k == 1 || k == 3) ? p.thigh.mass_kg : p.calf.mass_kg;
}
double LinkInertia(const ModelParameters& p, int k) {
  return k == 2 ? p.torso.inertia_kgm2
                : (k == 1 || k == 3) ? p.thigh.inertia_kgm2 : p.calf.inertia_kgm2;
}

using Jet1 = ceres::Jet<double, 1>;

// Positions and velocities (d/dt along qd) of the independent kinematics.
struct Motion {
  Body<double> pos;
  Vec2<double> com_vel[kNumJoints];
  double omega[kNumJoints];  // counter-clockwise angular rate of each link
};

Motion Move(const ModelParameters& p, const Vec5<double>& q, const Vec5<double>& qd) {
  Vec5<Jet1> qj;
  for (int i = 0; i < kNumJoints; ++i) {
    qj(i) = Jet1(q(i), 0);
    qj(i).v(0) = qd(i);
  }
  const Body<Jet1> b = WalkChain(p, qj);
  Motion m;
  m.pos = WalkChain(p, q);
  for (int k = 0; k < kNumJoints; ++k) {
    m.com_vel[k] = Vec2<double>(b.com[k](0).v(0), b.com[k](1).v(0));
    // omega_z = (d x ddot) / |d|^2 for the link's direction d.
    const Vec2<Jet1> d = b.to[k] - b.from[k];
    const double dx = d(0).a, dy = d(1).a, vx = d(0).v(0), vy = d(1).v(0);
    m.omega[k] = (dx * vy - dy * vx) / (dx * dx + dy * dy);
  }
  return m;
}

double IndependentKineticEnergy(const ModelParameters& p, const Vec5<double>& q,
                                const Vec5<double>& qd) {
  const Motion m = Move(p, q, qd);
  double t = 0.0;
  for (int k = 0; k < kNumJoints; ++k) {
    t += 0.5 * LinkMass(p, k) * m.com_vel[k].squaredNorm() +
         0.5 * LinkInertia(p, k) * m.omega[k] * m.omega[k];
  }
  return t;
}

double IndependentPotentialEnergy(const ModelParameters& p, const Vec5<double>& q) {
  const Body<double> b = WalkChain(p, q);
  double v = 0.0;
  for (int k = 0; k < kNumJoints; ++k) v += LinkMass(p, k) * p.gravity_mps2 * b.com[k](1);
  return v;
}

// Angular momentum about `point` (counter-clockwise), with every point of the
// robot shifted by `origin` (the frame's origin in world coordinates).
double AngularMomentum(const ModelParameters& p, const Vec5<double>& q,
                       const Vec5<double>& qd, const Vec2<double>& origin,
                       const Vec2<double>& origin_velocity, const Vec2<double>& point) {
  const Motion m = Move(p, q, qd);
  double h = 0.0;
  for (int k = 0; k < kNumJoints; ++k) {
    const Vec2<double> r = origin + m.pos.com[k] - point;
    const Vec2<double> v = origin_velocity + m.com_vel[k];
    h += LinkMass(p, k) * (r(0) * v(1) - r(1) * v(0)) + LinkInertia(p, k) * m.omega[k];
  }
  return h;
}

// --- Random states inside Table 2's boxes ----------------------------------
class RandomStates {
 public:
  explicit RandomStates(unsigned seed) : rng_(seed) {}
  Vec5<double> Q() {
    Vec5<double> q;
    for (int i = 0; i < kNumJoints; ++i) {
      q(i) = std::uniform_real_distribution<double>(bounds_.q_min(i), bounds_.q_max(i))(rng_);
    }
    return q;
  }
  Vec5<double> Qd() {
    Vec5<double> qd;
    for (int i = 0; i < kNumJoints; ++i) {
      qd(i) = std::uniform_real_distribution<double>(bounds_.qd_min(i), bounds_.qd_max(i))(rng_);
    }
    return qd;
  }
  Vec5<double> U(double limit) {
    Vec5<double> u;
    for (int i = 0; i < kNumJoints; ++i) {
      u(i) = std::uniform_real_distribution<double>(-limit, limit)(rng_);
    }
    return u;
  }

 private:
  std::mt19937 rng_;
  StateBounds bounds_;
};

constexpr int kTrials = 200;

TEST(ModelTest, MassMatrixIsSymmetricPositiveDefinite) {
  const BipedModel model;
  RandomStates random(1);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Mat5<double> M = model.MassMatrix(random.Q());
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-14 * M.cwiseAbs().maxCoeff());
    const Eigen::SelfAdjointEigenSolver<Mat5<double>> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST(ModelTest, KineticEnergyMatchesLinkVelocities) {
  const BipedModel model;
  RandomStates random(2);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random.Q(), qd = random.Qd();
    const double expected = IndependentKineticEnergy(model.parameters(), q, qd);
    EXPECT_NEAR(model.KineticEnergy(q, qd), expected, 1e-12 * expected);
  }
}

TEST(ModelTest, PotentialEnergyMatchesLinkHeights) {
  const BipedModel model;
  RandomStates random(3);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random.Q();
    EXPECT_NEAR(model.PotentialEnergy(q),
                IndependentPotentialEnergy(model.parameters(), q), 1e-10);
  }
}

TEST(ModelTest, PointsMatchChainWalk) {
  const BipedModel model;
  RandomStates random(4);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random.Q();
    const Body<double> b = WalkChain(model.parameters(), q);
    EXPECT_LT((model.Position(Point::kStanceKnee, q) - b.knee).norm(), 1e-14);
    EXPECT_LT((model.Position(Point::kHip, q) - b.hip).norm(), 1e-14);
    EXPECT_LT((model.Position(Point::kTorsoTop, q) - b.top).norm(), 1e-14);
    EXPECT_LT((model.Position(Point::kSwingKnee, q) - b.swing_knee).norm(), 1e-14);
    EXPECT_LT((model.Position(Point::kSwingFoot, q) - b.swing_foot).norm(), 1e-14);
    for (int k = 0; k < kNumJoints; ++k) {
      EXPECT_LT((model.Position(LinkCom(k), q) - b.com[k]).norm(), 1e-14);
    }
  }
}

TEST(ModelTest, JacobiansMatchChainWalkVelocities) {
  const BipedModel model;
  RandomStates random(5);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random.Q(), qd = random.Qd();
    const Motion m = Move(model.parameters(), q, qd);
    for (int k = 0; k < kNumJoints; ++k) {
      EXPECT_LT((model.Velocity(LinkCom(k), q, qd) - m.com_vel[k]).norm(), 1e-12);
    }
  }
}

// h_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) qd_j qd_k + dV/dq_i, with the
// derivatives of M and V by central differences.
TEST(ModelTest, BiasMatchesChristoffelFormFromNumericalDerivatives) {
  const BipedModel model;
  RandomStates random(6);
  const double step = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Vec5<double> q = random.Q(), qd = random.Qd();
    Mat5<double> dM[kNumJoints];
    Vec5<double> dV;
    for (int k = 0; k < kNumJoints; ++k) {
      const Vec5<double> e = step * Vec5<double>::Unit(k);
      dM[k] = (model.MassMatrix<double>(q + e) - model.MassMatrix<double>(q - e)) / (2 * step);
      dV(k) = (IndependentPotentialEnergy(model.parameters(), q + e) -
               IndependentPotentialEnergy(model.parameters(), q - e)) / (2 * step);
    }
    Vec5<double> expected = dV;
    for (int i = 0; i < kNumJoints; ++i) {
      for (int j = 0; j < kNumJoints; ++j) {
        for (int k = 0; k < kNumJoints; ++k) {
          expected(i) += (dM[k](i, j) - 0.5 * dM[i](j, k)) * qd(j) * qd(k);
        }
      }
    }
    const Vec5<double> h = model.Bias(q, qd);
    EXPECT_LT((h - expected).cwiseAbs().maxCoeff(), 1e-6) << "h = " << h.transpose()
                                                          << "\nexpected " << expected.transpose();
  }
}

TEST(ModelTest, InverseDynamicsInvertsForwardDynamics) {
  const BipedModel model;
  RandomStates random(7);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random.Q(), qd = random.Qd(), u = random.U(200);
    const Vec2<double> f(300.0 * (trial % 3 - 1), 50.0);
    const Vec5<double> qdd = model.ForwardDynamics(q, qd, u, f);
    EXPECT_LT((model.InverseDynamics(q, qd, qdd, f) - u).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// --- Energy along integrated motion ------------------------------------------
struct Rk4Result {
  Vec5<double> q, qd;
  double work;  // integral of qd^T u + v_hip . f
};

Rk4Result IntegrateRk4(const BipedModel& model, Vec5<double> q, Vec5<double> qd,
                       const Vec5<double>& u, const Vec2<double>& f, double dt,
                       double duration) {
  using Vec11 = Eigen::Matrix<double, 11, 1>;
  auto deriv = [&](const Vec11& x) {
    const Vec5<double> qq = x.head<5>(), qv = x.segment<5>(5);
    Vec11 dx;
    dx.head<5>() = qv;
    dx.segment<5>(5) = model.ForwardDynamics(qq, qv, u, f);
    dx(10) = qv.dot(u) + model.Velocity(Point::kHip, qq, qv).dot(f);
    return dx;
  };
  Vec11 x;
  x << q, qd, 0.0;
  const int steps = static_cast<int>(std::lround(duration / dt));
  for (int s = 0; s < steps; ++s) {
    const Vec11 k1 = deriv(x);
    const Vec11 k2 = deriv(x + 0.5 * dt * k1);
    const Vec11 k3 = deriv(x + 0.5 * dt * k2);
    const Vec11 k4 = deriv(x + dt * k3);
    x += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return {x.head<5>(), x.segment<5>(5), x(10)};
}

double TotalEnergy(const BipedModel& model, const Vec5<double>& q, const Vec5<double>& qd) {
  return model.KineticEnergy(q, qd) + model.PotentialEnergy(q);
}

TEST(ModelTest, PassiveMotionConservesEnergy) {
  const BipedModel model;
  const Vec5<double> q(0.1, -0.3, 0.2, -0.4, 0.3), qd(0.5, -1.0, 0.8, 1.0, -0.5);
  const Rk4Result r = IntegrateRk4(model, q, qd, Vec5<double>::Zero(), Vec2<double>::Zero(),
                                   1e-4, 0.5);
  const double e0 = TotalEnergy(model, q, qd);
  const double e1 = TotalEnergy(model, r.q, r.qd);
  // The motion must be far from trivial for the check to mean something.
  ASSERT_GT((r.q - q).norm(), 0.1);
  EXPECT_LT(std::abs(e1 - e0) / std::abs(e0), 1e-8) << e0 << " -> " << e1;
}

// E(t) - E(0) = integral of (qd^T u + v_hip . f): the RK4 error of the
// balance must vanish at fourth order.  Were dE/dt != qd^T u + v_hip . f, it
// would converge to that difference instead of to zero.
TEST(ModelTest, PowerOfTorquesAndHipForceChangesEnergy) {
  const BipedModel model;
  const Vec5<double> q(0.1, -0.3, 0.2, -0.4, 0.3), qd(0.5, -1.0, 0.8, 1.0, -0.5);
  const Vec5<double> u(5.0, -20.0, 30.0, 10.0, -5.0);
  const Vec2<double> f(40.0, -10.0);
  const double e0 = TotalEnergy(model, q, qd);
  auto balance_error = [&](double dt) {
    const Rk4Result r = IntegrateRk4(model, q, qd, u, f, dt, 0.5);
    EXPECT_GT(std::abs(r.work), 100.0);  // the torques do real work
    return std::abs(TotalEnergy(model, r.q, r.qd) - e0 - r.work) / std::abs(e0);
  };
  const double coarse = balance_error(1e-4), fine = balance_error(5e-5);
  EXPECT_LT(fine, 1e-8);
  EXPECT_GT(coarse / fine, 10.0) << coarse << " then " << fine;  // 2^4 = 16 ideally
}

// The same balance at an instant: dE/dt along the flow, by a central
// difference, equals the power of the torques and the hip force.
TEST(ModelTest, InstantaneousPowerBalance) {
  const BipedModel model;
  RandomStates random(11);
  const double step = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Vec5<double> q = random.Q(), qd = random.Qd(), u = random.U(100);
    const Vec2<double> f(150.0, 20.0);
    const Vec5<double> qdd = model.ForwardDynamics(q, qd, u, f);
    const double de_dt = (TotalEnergy(model, q + step * qd, qd + step * qdd) -
                          TotalEnergy(model, q - step * qd, qd - step * qdd)) / (2 * step);
    const double power = qd.dot(u) + model.Velocity(Point::kHip, q, qd).dot(f);
    EXPECT_NEAR(de_dt, power, 1e-6 * (1.0 + std::abs(power)));
  }
}

// --- Ground reaction ------------------------------------------------------------
TEST(ModelTest, GroundReactionAtRestUprightIsTheWeight) {
  const BipedModel model;
  const Vec5<double> zero = Vec5<double>::Zero();
  const Vec2<double> f = model.GroundReaction(zero, zero, zero, Vec2<double>(0.0, 0.0));
  EXPECT_NEAR(f(0), 0.0, 1e-12);
  EXPECT_NEAR(f(1), model.total_mass_kg() * 9.81, 1e-9);
  EXPECT_NEAR(model.total_mass_kg(), 50.0 + 2 * 5.68 + 2 * 6.90, 1e-12);
}

// Newton's law for the whole robot, with the centres of mass accelerated
// along the motion by second differences of the independent kinematics.
TEST(ModelTest, GroundReactionIsNewtonsLawOfTheIndependentKinematics) {
  const BipedModel model;
  const ModelParameters& p = model.parameters();
  RandomStates random(8);
  const double dt = 1e-4;
  for (int trial = 0; trial < 30; ++trial) {
    const Vec5<double> q = random.Q(), qd = random.Qd(), u = random.U(100);
    const Vec2<double> f_hip(200.0, -30.0);
    const Vec5<double> qdd = model.ForwardDynamics(q, qd, u, f_hip);
    // q(t) = q + qd t + qdd t^2 / 2 has these derivatives at t = 0.
    auto at = [&](double t) { return Vec5<double>(q + qd * t + 0.5 * qdd * t * t); };
    Vec2<double> momentum_rate = Vec2<double>::Zero();
    const Body<double> minus = WalkChain(p, at(-dt)), mid = WalkChain(p, at(0.0)),
                       plus = WalkChain(p, at(dt));
    for (int k = 0; k < kNumJoints; ++k) {
      momentum_rate += LinkMass(p, k) * (plus.com[k] - 2 * mid.com[k] + minus.com[k]) / (dt * dt);
    }
    const Vec2<double> expected =
        momentum_rate + Vec2<double>(0.0, model.total_mass_kg() * p.gravity_mps2) - f_hip;
    const Vec2<double> f = model.GroundReaction(q, qd, qdd, f_hip);
    EXPECT_LT((f - expected).norm(), 1e-3 * (1.0 + expected.norm()))
        << f.transpose() << " vs " << expected.transpose();
  }
}

// --- Impact -----------------------------------------------------------------
TEST(ModelTest, RelabellingIsAnInvolution) {
  const Mat5<double> R = BipedModel::RelabelMatrix();
  EXPECT_EQ((R * R - Mat5<double>::Identity()).cwiseAbs().maxCoeff(), 0.0);
}

// Random pre-impact states: the posture is random, the velocities random but
// with the swing foot moving down so that an impact makes sense.
class ImpactTest : public ::testing::Test {
 protected:
  const BipedModel model_;
  RandomStates random_{9};
};

TEST_F(ImpactTest, NewStanceFootStopsAndOldOneFollowsTheRigidBody) {
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random_.Q(), qd = random_.Qd();
    const ImpactResult<double> r = model_.Impact(q, qd);
    // Back in the old labels: the joint rates after impact, and the old swing
    // foot's world velocity = old stance foot's + J_swing qd_rel.
    const Vec5<double> qd_rel = BipedModel::Relabel(r.qd_plus);
    const Vec2<double> new_stance_velocity =
        r.old_stance_foot_velocity + model_.Velocity(Point::kSwingFoot, q, qd_rel);
    EXPECT_LT(new_stance_velocity.norm(), 1e-10);
    // In the new labels the old stance foot is the swing foot; pinned at the
    // new stance foot it must move as the impact says.
    EXPECT_LT((model_.Velocity(Point::kSwingFoot, r.q_plus, r.qd_plus) -
               r.old_stance_foot_velocity).norm(), 1e-10);
    EXPECT_EQ(r.q_plus, BipedModel::Relabel(q));
  }
}

TEST_F(ImpactTest, KineticEnergyDoesNotIncrease) {
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random_.Q(), qd = random_.Qd();
    const ImpactResult<double> r = model_.Impact(q, qd);
    EXPECT_LE(IndependentKineticEnergy(model_.parameters(), r.q_plus, r.qd_plus),
              IndependentKineticEnergy(model_.parameters(), q, qd) * (1 + 1e-12));
  }
}

TEST_F(ImpactTest, AngularMomentumAboutTheImpactPointIsConserved) {
  const ModelParameters& p = model_.parameters();
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random_.Q(), qd = random_.Qd();
    const ImpactResult<double> r = model_.Impact(q, qd);
    const Vec2<double> impact_point = WalkChain(p, q).swing_foot;
    const Vec2<double> zero = Vec2<double>::Zero();
    const double before = AngularMomentum(p, q, qd, zero, zero, impact_point);
    // After: the new frame has its origin at the impact point, at rest.
    const double after = AngularMomentum(p, r.q_plus, r.qd_plus, impact_point, zero,
                                         impact_point);
    EXPECT_NEAR(after, before, 1e-10 * (1.0 + std::abs(before)));
  }
}

TEST_F(ImpactTest, LinearMomentumChangeIsTheImpulse) {
  const ModelParameters& p = model_.parameters();
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec5<double> q = random_.Q(), qd = random_.Qd();
    const ImpactResult<double> r = model_.Impact(q, qd);
    const Motion before = Move(p, q, qd), after = Move(p, r.q_plus, r.qd_plus);
    Vec2<double> change = Vec2<double>::Zero();
    for (int k = 0; k < kNumJoints; ++k) {
      change += LinkMass(p, k) * (after.com_vel[k] - before.com_vel[k]);
    }
    EXPECT_LT((change - r.impulse).norm(), 1e-10 * (1.0 + r.impulse.norm()));
  }
}

// --- The paper's pre-impact posture --------------------------------------------
TEST(ModelTest, PaperPreImpactPostureIsDoubleSupport) {
  const BipedModel model;
  const Vec5<double> qf = PaperPreImpactPosture(model);
  const Vec2<double> foot = model.Position(Point::kSwingFoot, qf);
  EXPECT_LT(std::abs(foot(1)), 1e-12);
  EXPECT_NEAR(foot(0), 0.431943, 1e-6);
  const Vec5<double> expected_q(0.32, -0.07, -0.16, -0.41, 0.072101648152);
  EXPECT_LT((qf - expected_q).cwiseAbs().maxCoeff(), 1e-11);
  const Vec5<double> expected_rqf(-0.247898351848, -0.072101648152, 0.41, 0.16, 0.07);
  EXPECT_LT((BipedModel::Relabel(qf) - expected_rqf).cwiseAbs().maxCoeff(), 1e-11);
  const StateBounds bounds;
  EXPECT_TRUE(bounds.Contains(qf, Vec5<double>::Zero()));
  EXPECT_TRUE(bounds.Contains(BipedModel::Relabel(qf), Vec5<double>::Zero()));
}

TEST(ModelTest, TorsoMassScaleScalesTorsoOnly) {
  const ModelParameters p = ModelParameters().WithTorsoMassScale(1.5);
  EXPECT_DOUBLE_EQ(p.torso.mass_kg, 75.0);
  EXPECT_DOUBLE_EQ(p.torso.inertia_kgm2, 2.25);
  EXPECT_DOUBLE_EQ(p.thigh.mass_kg, 5.68);
  EXPECT_DOUBLE_EQ(p.calf.inertia_kgm2, 0.15);
  EXPECT_NEAR(BipedModel(p).total_mass_kg(), 75.0 + 2 * 5.68 + 2 * 6.90, 1e-12);
}

TEST(ModelTest, LeftThighPitchFollowsEq33) {
  const Vec5<double> q(0.1, 0.2, 0.3, 0.4, 0.5), qd(1, 2, 3, 4, 5);
  EXPECT_DOUBLE_EQ(LeftThighPitch(q, qd, true).pitch_rad, 0.1 + 0.2);
  EXPECT_DOUBLE_EQ(LeftThighPitch(q, qd, true).rate_radps, 3.0);
  EXPECT_DOUBLE_EQ(LeftThighPitch(q, qd, false).pitch_rad, 0.1 + 0.2 + 0.3 + 0.4);
  EXPECT_DOUBLE_EQ(LeftThighPitch(q, qd, false).rate_radps, 10.0);
  // Continuous across the relabelling: the left thigh is the same link.
  const Vec5<double> qr = BipedModel::Relabel(q);
  EXPECT_NEAR(LeftThighPitch(qr, qd, true).pitch_rad, LeftThighPitch(q, qd, false).pitch_rad,
              1e-15);
}

// --- Jets --------------------------------------------------------------------
using Jet10 = ceres::Jet<double, 10>;

// Every output of the model that the optimizer differentiates, stacked.
template <typename T>
Eigen::Matrix<T, Eigen::Dynamic, 1> ModelOutputs(const BipedModel& model, const Vec5<T>& q,
                                                 const Vec5<T>& qd) {
  const Vec5<T> u(T(0.0), T(30.0), T(-20.0), T(10.0), T(5.0));
  const Vec2<T> f(T(100.0), T(0.0));
  Mat5<T> M;
  Vec5<T> h;
  model.MassMatrixAndBias(q, qd, &M, &h);
  const Vec5<T> qdd = model.ForwardDynamics(q, qd, u, f);
  const Vec2<T> grf = model.GroundReaction(q, qd, qdd, f);
  const ImpactResult<T> imp = model.Impact(q, qd);
  Eigen::Matrix<T, Eigen::Dynamic, 1> out(25 + 5 + 5 + 2 + 5 + 2 + 2 + 2);
  int n = 0;
  for (int i = 0; i < 25; ++i) out(n++) = M(i);
  for (int i = 0; i < 5; ++i) out(n++) = h(i);
  for (int i = 0; i < 5; ++i) out(n++) = qdd(i);
  for (int i = 0; i < 2; ++i) out(n++) = grf(i);
  for (int i = 0; i < 5; ++i) out(n++) = imp.qd_plus(i);
  for (int i = 0; i < 2; ++i) out(n++) = imp.impulse(i);
  for (int i = 0; i < 2; ++i) out(n++) = imp.old_stance_foot_velocity(i);
  const Vec2<T> foot = model.Position(Point::kSwingFoot, q);
  for (int i = 0; i < 2; ++i) out(n++) = foot(i);
  return out;
}

TEST(ModelTest, JetValuesAndDerivativesMatchDoubleAndCentralDifferences) {
  const BipedModel model;
  RandomStates random(10);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec5<double> q = random.Q(), qd = random.Qd();
    Vec5<Jet10> qj, qdj;
    for (int i = 0; i < kNumJoints; ++i) {
      qj(i) = Jet10(q(i), i);
      qdj(i) = Jet10(qd(i), 5 + i);
    }
    const auto jet = ModelOutputs<Jet10>(model, qj, qdj);
    const auto value = ModelOutputs<double>(model, q, qd);
    // Five-point central difference: truncation error O(step^4), so a large
    // step keeps the round-off of the 5x5 solves small as well.
    const double step = 1e-3;
    for (int var = 0; var < 10; ++var) {
      auto outputs_at = [&](double offset) {
        Vec5<double> qq = q, qqd = qd;
        (var < 5 ? qq(var) : qqd(var - 5)) += offset;
        return ModelOutputs<double>(model, qq, qqd);
      };
      const auto numeric = ((-outputs_at(2 * step) + 8 * outputs_at(step) -
                             8 * outputs_at(-step) + outputs_at(-2 * step)) / (12 * step)).eval();
      for (int k = 0; k < value.size(); ++k) {
        if (var == 0) {
          EXPECT_NEAR(jet(k).a, value(k), 1e-12 * std::max(1.0, std::abs(value(k))))
              << "output " << k;
        }
        const double d = jet(k).v(var);
        EXPECT_NEAR(d, numeric(k), 1e-6 * std::max(1.0, std::abs(numeric(k))))
            << "output " << k << " variable " << var << " value " << value(k) << " q " << q.transpose() << " qd " << qd.transpose();
      }
    }
  }
}

}  // namespace
}  // namespace biped
