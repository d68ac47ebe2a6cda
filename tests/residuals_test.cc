// Every functor of residuals/ against numerical differentiation
// (ceres::GradientChecker) at random points: one typed test over the list of
// all functors, pure and penalized (Crocoddyl's pattern), and a check that
// the list names every functor class residuals/ declares, so that a new one
// cannot be left out.  Then each functor's value against a direct evaluation
// of its formula.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "biped/bounds.h"
#include "biped/gait.h"
#include "biped/io.h"
#include "biped/model.h"
#include "ceres/gradient_checker.h"
#include "gtest/gtest.h"
#include "residuals/box_constraint.h"
#include "residuals/constraint.h"
#include "residuals/cost_to_go_endpoint.h"
#include "residuals/discretization.h"
#include "residuals/dynamics_constraint.h"
#include "residuals/endpoint_cost.h"
#include "residuals/friction_cost.h"
#include "residuals/interpolated_foot_height_constraint.h"
#include "residuals/joint_rate_constraint.h"
#include "residuals/normal_force_constraint.h"
#include "residuals/penalty.h"
#include "residuals/periodicity_constraint.h"
#include "residuals/rhc_impact_map.h"
#include "residuals/rhc_interval_residual.h"
#include "residuals/rhc_stage_cost.h"
#include "residuals/rhc_step_model.h"
#include "residuals/speed_cost.h"
#include "residuals/swing_foot_height_constraint.h"
#include "residuals/torque_cost.h"
#include "residuals/touchdown_velocity_constraint.h"

namespace biped {
namespace {

constexpr int kPoints = 20;
constexpr int kN = 50;

using Blocks = std::vector<std::vector<double>>;

class RandomPoint {
 public:
  explicit RandomPoint(unsigned seed) : rng_(seed) {}
  // A posture inside Table 2's box, and neighbours a small step away, so that
  // the finite differences of eq. 13-14 give velocities of a few rad/s.
  std::vector<double> Q() {
    std::vector<double> q(kNumJoints);
    for (int i = 0; i < kNumJoints; ++i) q[i] = Uniform(bounds_.q_min(i), bounds_.q_max(i));
    return q;
  }
  std::vector<double> Near(const std::vector<double>& q, double scale) {
    std::vector<double> out = q;
    for (double& v : out) v += scale * Uniform(-1, 1);
    return out;
  }
  std::vector<double> U() {
    std::vector<double> u(kNumJoints);
    for (double& v : u) v = Uniform(-100, 100);
    return u;
  }
  double Duration() { return Uniform(0.5, 1.0); }
  double Uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  // The stencil q(j-1), q(j), q(j+1) and T.
  Blocks StencilAndDuration(double step) {
    const auto q = Q();
    return {Near(q, step), q, Near(q, step), {Duration()}};
  }

 private:
  std::mt19937 rng_;
  StateBounds bounds_;
};

// GradientChecker differentiates numerically by Ridders' extrapolation, whose
// first step is 2^5 max(s, s |x|) for s = ridders_relative_initial_step_size:
// with the default s = 1e-2 that is 0.32 rad, too far for the 5x5 solves of
// the friction and impact terms (off by 1e-3 relative) and across the kinks of
// the one-sided penalties.  s = 1e-5 starts at 3.2e-4 and agrees with the
// Jets to ~1e-10.
constexpr double kRiddersStep = 1e-5;
constexpr double kGradientTolerance = 1e-6;
// The one-sided penalties have a kink where c + lambda / rho = 0, with no
// derivative; points are drawn farther from it than the numerical steps reach.
constexpr double kKinkMargin = 0.01;

void ExpectGradientsMatch(const ceres::CostFunction* cost, Blocks blocks,
                          const std::string& what) {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = kRiddersStep;
  ceres::GradientChecker checker(
      cost, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), options);
  std::vector<double*> params;
  for (auto& b : blocks) params.push_back(b.data());
  ceres::GradientChecker::ProbeResults results;
  std::string at;
  for (const auto& b : blocks) {
    at += "\n ";
    for (double v : b) at += " " + FormatDouble(v);
  }
  EXPECT_TRUE(checker.Probe(params.data(), kGradientTolerance, &results))
      << what << " at" << at << "\n" << results.error_log;
  EXPECT_LT(results.maximum_relative_error, kGradientTolerance) << what;
}

// --- The functors, one case each: its class name, a random instance and a
// random point.  Constraints are probed pure (their values) and penalized.

struct DynamicsCase {
  using Functor = DynamicsConstraint;
  static constexpr const char* kName = "DynamicsConstraint";
  static Functor Make(RandomPoint&) { return Functor(&Model(), kN); }
  static Blocks Point(RandomPoint& r) {
    Blocks b = r.StencilAndDuration(0.05);
    b.insert(b.begin() + 3, r.U());  // q(j-1), q(j), q(j+1), u(j), T
    return b;
  }
  static const BipedModel& Model() {
    static const BipedModel model;
    return model;
  }
};

struct PeriodicityCase {
  using Functor = PeriodicityConstraint;
  static constexpr const char* kName = "PeriodicityConstraint";
  static Functor Make(RandomPoint&) { return Functor(&DynamicsCase::Model(), kN); }
  static Blocks Point(RandomPoint& r) {
    const auto q0 = r.Q(), qe = r.Q();
    return {r.Near(q0, 0.05), q0, r.Near(q0, 0.05), r.Near(qe, 0.1), r.Near(qe, 0.05), qe,
            {r.Duration()}};
  }
};

struct JointRateCase {
  using Functor = JointRateConstraint;
  static constexpr const char* kName = "JointRateConstraint";
  static Functor Make(RandomPoint& r) {
    const StateBounds b;
    return Functor(kN,
                   r.Uniform(0, 1) < 0.5 ? Functor::Stencil::kCentral
                                         : Functor::Stencil::kBackward,
                   b.qd_min, b.qd_max);
  }
  // Steps of up to 0.1 rad over dt = T / 50: some rates leave the box.
  static Blocks Point(RandomPoint& r) { return r.StencilAndDuration(0.1); }
};

struct BoxCase {
  using Functor = BoxConstraint;
  static constexpr const char* kName = "BoxConstraint";
  static Functor Make(RandomPoint&) {
    const StateBounds b;
    return Functor(b.q_min, b.q_max);
  }
  // Beyond the box on either side too.
  static Blocks Point(RandomPoint& r) { return {r.Near(r.Q(), 0.3)}; }
};

struct SwingFootHeightCase {
  using Functor = SwingFootHeightConstraint;
  static constexpr const char* kName = "SwingFootHeightConstraint";
  static Functor Make(RandomPoint& r) {
    return Functor(&DynamicsCase::Model(), r.Uniform(0.0, 0.1));
  }
  static Blocks Point(RandomPoint& r) { return {r.Q()}; }
};

// Half the cases on the last interval (kLast, where the landing profile's
// ramp is active at every sample), the others anywhere; a random landing
// profile, or none.
struct InterpolatedFootHeightCase {
  using Functor = InterpolatedFootHeightConstraint;
  static constexpr const char* kName = "InterpolatedFootHeightConstraint";
  static Functor Make(RandomPoint& r) {
    const int interval = r.Uniform(0, 1) < 0.5 ? kN - 1 : static_cast<int>(r.Uniform(0, kN));
    LandingProfile profile;
    if (r.Uniform(0, 1) < 0.8) profile = {r.Uniform(0.003, 0.01), r.Uniform(0.1, 0.5)};
    return Functor(&DynamicsCase::Model(), kN, interval, profile);
  }
  // Four consecutive nodes a step apart, and T.
  static Blocks Point(RandomPoint& r) {
    const auto q = r.Q();
    const auto b = r.Near(q, 0.05), c = r.Near(b, 0.05), d = r.Near(c, 0.05);
    return {q, b, c, d, {r.Duration()}};
  }
};

struct TouchdownVelocityCase {
  using Functor = TouchdownVelocityConstraint;
  static constexpr const char* kName = "TouchdownVelocityConstraint";
  static Functor Make(RandomPoint& r) {
    return Functor(&DynamicsCase::Model(), kN, r.Uniform(0.0, 0.5));
  }
  static Blocks Point(RandomPoint& r) { return r.StencilAndDuration(0.05); }
};

struct NormalForceCase {
  using Functor = NormalForceConstraint;
  static constexpr const char* kName = "NormalForceConstraint";
  static Functor Make(RandomPoint& r) {
    return Functor(&DynamicsCase::Model(), kN, r.Uniform(0.0, 50.0));
  }
  static Blocks Point(RandomPoint& r) { return r.StencilAndDuration(0.05); }
};

// A cost term's weight w_j(T) at a random node (eq. 15).
NodeWeight RandomNodeWeight(RandomPoint& r) {
  return NodeWeight(static_cast<int>(r.Uniform(0, kN)), kN, std::exp(-1.0),
                    NodeWeight::Horizon::kInfinite);
}

struct TorqueCostCase {
  using Functor = TorqueCost;
  static constexpr const char* kName = "TorqueCost";
  static Functor Make(RandomPoint& r) {
    return Functor(RandomNodeWeight(r), 1e-4);
  }
  static Blocks Point(RandomPoint& r) { return {r.U(), {r.Duration()}}; }
};

struct SpeedCostCase {
  using Functor = SpeedCost;
  static constexpr const char* kName = "SpeedCost";
  static Functor Make(RandomPoint& r) {
    return Functor(&DynamicsCase::Model(), kN, RandomNodeWeight(r), 100.0, 0.5);
  }
  static Blocks Point(RandomPoint& r) { return r.StencilAndDuration(0.05); }
};

struct FrictionCostCase {
  using Functor = FrictionCost;
  static constexpr const char* kName = "FrictionCost";
  static Functor Make(RandomPoint& r) {
    return Functor(&DynamicsCase::Model(), kN, RandomNodeWeight(r), 1e-6);
  }
  static Blocks Point(RandomPoint& r) { return SpeedCostCase::Point(r); }
};

// The RHC's functors read the current state and reference from RhcConstants:
// a posture 0.1 rad inside Table 2's box, rates of a few rad/s.
RhcConstants RandomConstants(RandomPoint& r) {
  RhcConstants c;
  const StateBounds b;
  for (int i = 0; i < kNumJoints; ++i) {
    c.q0[i] = r.Uniform(b.q_min(i) + 0.1, b.q_max(i) - 0.1);
    c.qd0[i] = r.Uniform(-3, 3);
    c.reference[i] = c.q0[i] + r.Uniform(-0.05, 0.05);
    c.reference[kNumJoints + i] = r.Uniform(-3, 3);
  }
  return c;
}

struct EndpointCostCase {
  using Functor = EndpointCost;
  static constexpr const char* kName = "EndpointCost";
  static Functor Make(RandomPoint& r) {
    static RhcConstants constants;
    constants = RandomConstants(r);
    static double sf[2 * kNumJoints];
    for (double& w : sf) w = r.Uniform(0.0, 1e4);
    return Functor(sf, 0.03, &constants);
  }
  static Blocks Point(RandomPoint& r) { return {r.Q()}; }
};

struct RhcIntervalCase {
  using Functor = RhcIntervalResidual;
  static constexpr const char* kName = "RhcIntervalResidual";
  static constexpr double kHorizon_s = 0.01;
  static RhcConstants& Constants() {
    static RhcConstants constants;
    return constants;
  }
  static Functor Make(RandomPoint& r) {
    RhcConstants& constants = Constants();
    constants = RandomConstants(r);
    static Penalty dynamics(DynamicsConstraint::kKind, DynamicsConstraint::kNumResiduals, 1e4);
    static Penalty rate(JointRateConstraint::kKind, JointRateConstraint::kNumResiduals, 1e4);
    static Penalty limit(BoxConstraint::kKind, BoxConstraint::kNumResiduals, 1e4);
    const StateBounds b;
    const double tc = kHorizon_s;
    const NodeWeight w(0, 1, std::exp(-1.0), NodeWeight::Horizon::kFinite);
    const BipedModel& model = DynamicsCase::Model();
    return Functor(
        tc, &constants, Penalized<DynamicsConstraint>(DynamicsConstraint(&model, 1), &dynamics),
        TorqueCost(w, 1e-4), SpeedCost(&model, 1, w, 100.0, 0.5), FrictionCost(&model, 1, w, 1e-6),
        Penalized<JointRateConstraint>(
            JointRateConstraint(1, JointRateConstraint::Stencil::kBackward, b.qd_min, b.qd_max),
            &rate),
        Penalized<BoxConstraint>(BoxConstraint(b.q_min, b.q_max), &limit));
  }
  // q(1) within 1 mrad of q(t) + Tc qd(t): inside the q box by 0.1 rad and
  // qd(1) within 0.2 rad/s of qd(t), inside the qd box by more than 1.8 rad/s,
  // far from the one-sided rows' kinks (the penalized test has them).
  static Blocks Point(RandomPoint& r) {
    const RhcConstants& c = Constants();
    std::vector<double> q1(kNumJoints);
    for (int i = 0; i < kNumJoints; ++i) {
      q1[i] = c.q0[i] + kHorizon_s * c.qd0[i] + r.Uniform(-1e-3, 1e-3);
    }
    return {q1, r.U()};
  }
};

// The cost-to-go's functors: a state (q in Table 2's box, qd of a few rad/s)
// and a torque.
std::vector<double> RandomState(RandomPoint& r) {
  std::vector<double> x = r.Q();
  for (int i = 0; i < kNumJoints; ++i) x.push_back(r.Uniform(-3, 3));
  return x;
}

struct RhcStepModelCase {
  using Functor = RhcStepModel;
  static constexpr const char* kName = "RhcStepModel";
  static Functor Make(RandomPoint& r) {
    return Functor(&DynamicsCase::Model(), r.Uniform(0.001, 0.03));
  }
  static Blocks Point(RandomPoint& r) { return {RandomState(r), r.U()}; }
};

struct RhcStageCostCase {
  using Functor = RhcStageCost;
  static constexpr const char* kName = "RhcStageCost";
  static Functor Make(RandomPoint& r) {
    return Functor(&DynamicsCase::Model(), r.Uniform(0.001, 0.03), std::exp(-1.0), 1e-4, 100.0,
                   1e-6, 0.5);
  }
  static Blocks Point(RandomPoint& r) { return RhcStepModelCase::Point(r); }
};

struct RhcImpactMapCase {
  using Functor = RhcImpactMap;
  static constexpr const char* kName = "RhcImpactMap";
  static Functor Make(RandomPoint&) { return Functor(&DynamicsCase::Model()); }
  static Blocks Point(RandomPoint& r) { return {RandomState(r)}; }
};

struct CostToGoEndpointCase {
  using Functor = CostToGoEndpoint;
  static constexpr const char* kName = "CostToGoEndpoint";
  static Functor Make(RandomPoint& r) {
    static RhcConstants constants;
    static CostToGoConstants expansion;
    constants = RandomConstants(r);
    for (double& v : expansion.reference) v = r.Uniform(-1, 1);
    for (double& v : expansion.r) v = r.Uniform(-100, 100);
    for (double& v : expansion.c) v = r.Uniform(-10, 10);
    expansion.sqrt_discount = r.Uniform(0.9, 1.0);
    return Functor(0.01, &constants, &expansion);
  }
  static Blocks Point(RandomPoint& r) { return {r.Q()}; }
};

// --- The typed test.

template <typename Case>
class FunctorTest : public ::testing::Test {};

using AllFunctors =
    ::testing::Types<DynamicsCase, PeriodicityCase, JointRateCase, BoxCase, SwingFootHeightCase,
                     InterpolatedFootHeightCase, TouchdownVelocityCase, NormalForceCase,
                     TorqueCostCase, SpeedCostCase, FrictionCostCase, EndpointCostCase,
                     RhcIntervalCase, RhcStepModelCase, RhcStageCostCase, RhcImpactMapCase,
                     CostToGoEndpointCase>;
TYPED_TEST_SUITE(FunctorTest, AllFunctors);

template <typename F>
constexpr bool kIsConstraint = false;
template <>
constexpr bool kIsConstraint<DynamicsConstraint> = true;
template <>
constexpr bool kIsConstraint<PeriodicityConstraint> = true;
template <>
constexpr bool kIsConstraint<JointRateConstraint> = true;
template <>
constexpr bool kIsConstraint<BoxConstraint> = true;
template <>
constexpr bool kIsConstraint<SwingFootHeightConstraint> = true;
template <>
constexpr bool kIsConstraint<InterpolatedFootHeightConstraint> = true;
template <>
constexpr bool kIsConstraint<TouchdownVelocityConstraint> = true;
template <>
constexpr bool kIsConstraint<NormalForceConstraint> = true;

// Residuals evaluated at a point (double).
template <typename F>
std::vector<double> Evaluate(const ceres::CostFunction& cost, Blocks blocks) {
  std::vector<const double*> params;
  for (const auto& b : blocks) params.push_back(b.data());
  std::vector<double> r(cost.num_residuals());
  EXPECT_TRUE(cost.Evaluate(params.data(), r.data(), nullptr));
  return r;
}

TYPED_TEST(FunctorTest, JacobianMatchesNumericalDifferentiation) {
  using Case = TypeParam;
  using F = typename Case::Functor;
  RandomPoint r(std::hash<std::string>()(Case::kName) % 1000);
  for (int k = 0; k < kPoints; ++k) {
    std::unique_ptr<ceres::CostFunction> cost(CreateAutoDiff(new F(Case::Make(r))));
    ExpectGradientsMatch(cost.get(), Case::Point(r), Case::kName);
  }
}

// Penalized<C> with nonzero multipliers, on both sides of every one-sided
// row, clear of the kinks.
TYPED_TEST(FunctorTest, PenalizedJacobianMatchesNumericalDifferentiation) {
  using Case = TypeParam;
  using F = typename Case::Functor;
  if constexpr (kIsConstraint<F>) {
    RandomPoint r(std::hash<std::string>()(Case::kName) % 1000 + 1);
    int probed = 0, active = 0, inactive = 0;
    for (int attempt = 0; probed < kPoints && attempt < 100 * kPoints; ++attempt) {
      const F functor = Case::Make(r);
      const Blocks point = Case::Point(r);
      std::unique_ptr<ceres::CostFunction> pure(CreateAutoDiff(new F(functor)));
      const std::vector<double> values = Evaluate<F>(*pure, point);
      constexpr int kRows = NumConstraintRows(F::kKind, F::kNumResiduals);
      double rows[kRows];
      ConstraintRows(F::kKind, F::kNumResiduals, values.data(), functor.lower().data(),
                     functor.upper().data(), rows);
      // Multipliers from a random earlier point: c + lambda / rho anywhere.
      Penalty penalty(F::kKind, F::kNumResiduals, r.Uniform(0.5, 5.0));
      double shift[kRows];
      for (double& s : shift) s = r.Uniform(-0.1, 0.1);
      penalty.UpdateMultipliers(shift);
      bool near_kink = false;
      for (int i = 0; i < kRows; ++i) {
        const double shifted = rows[i] + penalty.lambda()[i] / penalty.rho();
        near_kink |= F::kKind != ConstraintKind::kEquality && std::abs(shifted) < kKinkMargin;
        (shifted > 0 ? active : inactive) += 1;
      }
      if (near_kink) continue;
      std::unique_ptr<ceres::CostFunction> cost(Penalized<F>::Create(functor, &penalty));
      ExpectGradientsMatch(cost.get(), point, std::string("Penalized<") + Case::kName + ">");
      ++probed;
    }
    EXPECT_EQ(probed, kPoints);
    if (F::kKind != ConstraintKind::kEquality) {
      EXPECT_GT(active, 0);  // both sides of the one-sided rows were probed
      EXPECT_GT(inactive, 0);
    }
  }
}

template <typename... Cases>
std::set<std::string> CaseNames(::testing::Types<Cases...>) {
  return {Cases::kName...};
}

// The typed list names every functor class of residuals/: a class that
// declares kNumResiduals (Ceres' functor interface).
TEST(FunctorListTest, NamesEveryFunctorOfResiduals) {
  const std::set<std::string> listed = CaseNames(AllFunctors());
  const std::regex class_declaration(R"(^class (\w+)\b[^{;]*\{)");
  std::set<std::string> declared;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(BIPED_SOURCE_DIR) + "/residuals")) {
    std::ifstream in(entry.path());
    std::string line, current;
    while (std::getline(in, line)) {
      std::smatch match;
      if (std::regex_search(line, match, class_declaration)) current = match[1];
      if (!current.empty() && line.find("static constexpr int kNumResiduals") != std::string::npos) {
        declared.insert(current);
      }
    }
  }
  // Penalized<C> is the adapter (probed for every constraint above).
  declared.erase("Penalized");
  for (const std::string& name : declared) {
    EXPECT_TRUE(listed.count(name)) << name << " (residuals/) has no case in AllFunctors";
  }
  EXPECT_EQ(declared.size(), listed.size());
}

// DynamicsConstraint's chain-rule evaluation (the gait problem's): against
// numerical differentiation, pure and penalized, and against the direct
// autodiff's values and Jacobian (the same up to round-off).
TEST(FunctorTest, DynamicsByTheChainRuleMatchesTheDirectJacobian) {
  const BipedModel& model = DynamicsCase::Model();
  const DynamicsConstraint direct(&model, kN);
  const DynamicsConstraint chained(&model, kN, DynamicsConstraint::Evaluation::kChainRule);
  std::unique_ptr<ceres::CostFunction> a(CreateAutoDiff(new DynamicsConstraint(direct)));
  std::unique_ptr<ceres::CostFunction> b(CreateAutoDiff(new DynamicsConstraint(chained)));
  Penalty penalty(DynamicsConstraint::kKind, DynamicsConstraint::kNumResiduals, 2.0);
  RandomPoint r(17);
  for (int k = 0; k < kPoints; ++k) {
    Blocks point = DynamicsCase::Point(r);
    ExpectGradientsMatch(b.get(), point, "DynamicsConstraint (chain rule)");
    double shift[kNumJoints];
    for (double& v : shift) v = r.Uniform(-0.1, 0.1);
    penalty.UpdateMultipliers(shift);
    std::unique_ptr<ceres::CostFunction> penalized(
        Penalized<DynamicsConstraint>::Create(chained, &penalty));
    ExpectGradientsMatch(penalized.get(), point, "Penalized<DynamicsConstraint (chain rule)>");

    std::vector<const double*> params;
    for (const auto& block : point) params.push_back(block.data());
    double va[kNumJoints], vb[kNumJoints];
    std::vector<std::vector<double>> ja, jb;
    std::vector<double*> pa, pb;
    for (const auto& block : point) {
      ja.emplace_back(kNumJoints * block.size());
      jb.emplace_back(kNumJoints * block.size());
    }
    for (size_t i = 0; i < point.size(); ++i) {
      pa.push_back(ja[i].data());
      pb.push_back(jb[i].data());
    }
    ASSERT_TRUE(a->Evaluate(params.data(), va, pa.data()));
    ASSERT_TRUE(b->Evaluate(params.data(), vb, pb.data()));
    double largest = 0.0;
    for (const auto& column : ja) {
      for (const double v : column) largest = std::max(largest, std::abs(v));
    }
    for (int i = 0; i < kNumJoints; ++i) {
      EXPECT_NEAR(vb[i], va[i], 1e-12 * (1.0 + std::abs(va[i]))) << "value " << i;
    }
    for (size_t i = 0; i < ja.size(); ++i) {
      for (size_t e = 0; e < ja[i].size(); ++e) {
        EXPECT_NEAR(jb[i][e], ja[i][e], 1e-12 * largest) << "block " << i << " entry " << e;
      }
    }
  }
}

// --- Values against their formulas.

TEST(ResidualsTest, DynamicsConstraintIsTheEquationOfMotion) {
  const BipedModel model;
  const DynamicsConstraint f(&model, kN);
  RandomPoint r(2);
  const auto q = r.Q(), qp = r.Near(q, 0.05), qn = r.Near(q, 0.05), u = r.U();
  const double T = 0.8, dt = T / kN;
  Vec5<double> qd, qdd;
  for (int i = 0; i < 5; ++i) {
    qd(i) = (qn[i] - qp[i]) / (2 * dt);
    qdd(i) = (qn[i] - 2 * q[i] + qp[i]) / (dt * dt);
  }
  const Vec5<double> expected =
      model.InverseDynamics(Vec5<double>(q.data()), qd, qdd, Vec2<double>(0, 0)) -
      Vec5<double>(u.data());
  double defect[5];
  ASSERT_TRUE(f(qp.data(), q.data(), qn.data(), u.data(), &T, defect));
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(defect[i], expected(i), 1e-9);
}

TEST(ResidualsTest, TorqueCostIsTheWeightedSquaredTorque) {
  // r^T r = wu w_j |u|^2 with w_j = eps^(j T / N) (T / N) / (1 - eps^T).
  const double T = 0.8, eps = std::exp(-1.0);
  const NodeWeight w(10, kN, eps, NodeWeight::Horizon::kInfinite);
  const TorqueCost f(w, 1e-4);
  const double u[5] = {0, 10, -20, 30, 5};
  double res[5];
  ASSERT_TRUE(f(u, &T, res));
  double rr = 0, uu = 0;
  for (int i = 0; i < 5; ++i) rr += res[i] * res[i], uu += u[i] * u[i];
  const double wj = std::pow(eps, 10 * T / kN) * (T / kN) / (1 - std::pow(eps, T));
  EXPECT_NEAR(rr, 1e-4 * wj * uu, 1e-15);
  // The finite horizon of eq. 30 has no 1 / (1 - eps^T).
  const NodeWeight wf(0, 1, eps, NodeWeight::Horizon::kFinite);
  EXPECT_NEAR(wf(0.01), 0.01, 1e-17);
}

TEST(ResidualsTest, SpeedCostIsTheHipVelocity) {
  // The hip's velocity by finite differences of its position along the node
  // stencil: (p_hip(q(j+1)) - p_hip(q(j-1))) / (2 dt) to first order.
  const BipedModel model;
  const double T = 0.8, dt = T / kN;
  const NodeWeight w(0, kN, std::exp(-1.0), NodeWeight::Horizon::kInfinite);
  const SpeedCost f(&model, kN, w, 1.0, 0.0);
  const Vec5<double> q(0.1, -0.2, 0.1, -0.1, 0.2), step(1e-6, -2e-6, 1e-6, 3e-6, 0);
  const Vec5<double> qp = q - step, qn = q + step;
  double res;
  ASSERT_TRUE(f(qp.data(), q.data(), qn.data(), &T, &res));
  const double v = (model.Position(Point::kHip, qn)(0) - model.Position(Point::kHip, qp)(0)) /
                   (2 * dt);
  EXPECT_NEAR(res / std::sqrt(w(T)), v, 1e-9);
}

TEST(ResidualsTest, PeriodicityConstraintIsZeroOnAnImpactConsistentPair) {
  const BipedModel model;
  const PeriodicityConstraint f(&model, kN);
  const double T = 0.8, dt = T / kN;
  // End of a step: q(N-2), q(N-1), q(N) on a line with velocity qd_end.
  const Vec5<double> q_end(0.32, -0.07, -0.16, -0.41, 0.07), qd_end(0.8, -0.5, 0.3, 1.0, -1.0);
  const Vec5<double> q_b1 = q_end - dt * qd_end, q_b2 = q_end - 2 * dt * qd_end;
  const ImpactResult<double> imp = model.Impact(q_end, qd_end);
  // Start of the next: q(0) = q+, and q(-1), q(1) with central velocity qd+.
  const Vec5<double> q0 = imp.q_plus, qg = q0 - dt * imp.qd_plus, q1 = q0 + dt * imp.qd_plus;
  double res[10];
  ASSERT_TRUE(f(qg.data(), q0.data(), q1.data(), q_b2.data(), q_b1.data(), q_end.data(), &T, res));
  for (double v : res) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(ResidualsTest, BoxAndFootHeightRowsAreTheirInequalities) {
  // c = (v - upper, lower - v) for a box, lower - v for a lower bound.
  const BoxConstraint box(Vec5<double>::Constant(-1.0), Vec5<double>::Constant(2.0));
  const double x[5] = {-3, 0, 2, 5, 1};
  double v[5], c[10];
  ASSERT_TRUE(box(x, v));
  ConstraintRows(BoxConstraint::kKind, 5, v, box.lower().data(), box.upper().data(), c);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(c[i], x[i] - 2.0);
    EXPECT_EQ(c[5 + i], -1.0 - x[i]);
  }
  EXPECT_EQ(RowViolation(ConstraintKind::kBox, 10, c), 3.0);  // x = 5 against 2
  const BipedModel model;
  const SwingFootHeightConstraint height(&model, 0.05);
  const Vec5<double> qf = PaperPreImpactPosture(model);  // foot on the ground
  double h;
  ASSERT_TRUE(height(qf.data(), &h));
  EXPECT_NEAR(h, 0.0, 1e-12);
  ConstraintRows(SwingFootHeightConstraint::kKind, 1, &h, height.lower().data(),
                 height.upper().data(), c);
  EXPECT_NEAR(RowViolation(ConstraintKind::kLowerBound, 1, c), 0.05, 1e-12);
}

// The samples are the gait file's interpolant (InterpolateGait, which the
// simulator's references use) less the landing profile, on an inner and on
// the last interval.
TEST(ResidualsTest, InterpolatedFootHeightIsTheGaitInterpolantAboveTheProfile) {
  const BipedModel model;
  const LandingProfile profile{0.005, 0.2};
  RandomPoint r(7);
  for (const int j : {3, kN / 2 + 4, kN - 1}) {
    const double T = 0.8, dt = T / kN;
    const auto a = r.Q(), b = r.Near(a, 0.05), c = r.Near(b, 0.05), d = r.Near(c, 0.05);
    const InterpolatedFootHeightConstraint f(&model, kN, j, profile);
    double v[InterpolatedFootHeightConstraint::kNumResiduals];
    ASSERT_TRUE(f(a.data(), b.data(), c.data(), d.data(), &T, v));
    // A gait whose nodes j, j+1 carry the stencil's q and qd (the others are
    // not read).
    Gait gait;
    gait.T = T;
    gait.N = kN;
    gait.nodes.resize(kN + 1);
    const Vec5<double> qa(a.data()), qb(b.data()), qc(c.data()), qd(d.data());
    if (j < kN - 1) {
      gait.nodes[j].q = qb;
      gait.nodes[j].qd = (qc - qa) / (2 * dt);
      gait.nodes[j + 1].q = qc;
      gait.nodes[j + 1].qd = (qd - qb) / (2 * dt);
    } else {
      gait.nodes[j].q = qc;
      gait.nodes[j].qd = (qd - qb) / (2 * dt);
      gait.nodes[j + 1].q = qd;
      gait.nodes[j + 1].qd = (3 * qd - 4 * qc + qb) / (2 * dt);
    }
    for (int k = 0; k < InterpolatedFootHeightConstraint::kNumResiduals; ++k) {
      const double t = (j + (k + 0.5) / InterpolatedFootHeightConstraint::kNumResiduals) * dt;
      const double height = model.Position(Point::kSwingFoot, InterpolateGait(gait, t).q)(1);
      const double least = 2 * j >= kN ? std::min(0.005, 0.2 * (T - t)) : 0.0;
      EXPECT_NEAR(v[k], height - least, 1e-12) << "interval " << j << " sample " << k;
    }
  }
}

// The touchdown speed is minus the swing foot's vertical velocity with qd(N)
// the backward difference.
TEST(ResidualsTest, TouchdownVelocityIsTheSwingFootsDescent) {
  const BipedModel model;
  RandomPoint r(8);
  const auto a = r.Q(), b = r.Near(a, 0.05), c = r.Near(b, 0.05);
  const double T = 0.8, dt = T / kN;
  const TouchdownVelocityConstraint f(&model, kN, 0.2);
  double v;
  ASSERT_TRUE(f(a.data(), b.data(), c.data(), &T, &v));
  const Vec5<double> q(c.data());
  const Vec5<double> qd = (3 * q - 4 * Vec5<double>(b.data()) + Vec5<double>(a.data())) / (2 * dt);
  EXPECT_NEAR(v, -(model.Jacobian(Point::kSwingFoot, q) * qd)(1), 1e-12);
  EXPECT_EQ(f.lower()[0], 0.2);
}

// f1v of the inverse dynamics in kN, its bound too.
TEST(ResidualsTest, NormalForceIsTheVerticalGroundReactionInKilonewtons) {
  const BipedModel model;
  RandomPoint r(9);
  const auto q = r.Q(), qp = r.Near(q, 0.05), qn = r.Near(q, 0.05);
  const double T = 0.8, dt = T / kN;
  Vec5<double> qd, qdd;
  for (int i = 0; i < 5; ++i) {
    qd(i) = (qn[i] - qp[i]) / (2 * dt);
    qdd(i) = (qn[i] - 2 * q[i] + qp[i]) / (dt * dt);
  }
  const NormalForceConstraint f(&model, kN, 10.0);
  double v;
  ASSERT_TRUE(f(qp.data(), q.data(), qn.data(), &T, &v));
  EXPECT_NEAR(v, model.GroundReaction(Vec5<double>(q.data()), qd, qdd, Vec2<double>(0, 0))(1) / 1e3,
              1e-12);
  EXPECT_EQ(f.lower()[0], 0.01);
}

TEST(ResidualsTest, PenaltyIsTheAugmentedLagrangian) {
  // 1/2 r^2 - (lambda c + rho c^2 / 2) is independent of c where active.
  Penalty eq(ConstraintKind::kEquality, 1, 7.0);
  const double c0 = 0.3;
  eq.UpdateMultipliers(&c0);  // lambda = 2.1
  EXPECT_DOUBLE_EQ(eq.lambda()[0], 2.1);
  double r;
  for (double c : {-1.0, 0.0, 0.5}) {
    eq.Apply(&c, &r);
    EXPECT_NEAR(0.5 * r * r - (2.1 * c + 3.5 * c * c), 0.5 * 2.1 * 2.1 / 7.0, 1e-12);
  }
  Penalty ineq(ConstraintKind::kLowerBound, 1, 7.0);
  const double satisfied = -1.0;
  ineq.UpdateMultipliers(&satisfied);
  EXPECT_EQ(ineq.lambda()[0], 0.0);  // projected
  ineq.Apply(&satisfied, &r);
  EXPECT_EQ(r, 0.0);
  const double violated = 0.2;
  ineq.Apply(&violated, &r);
  EXPECT_NEAR(r, std::sqrt(7.0) * 0.2, 1e-15);
}

// A row inactive at the point (a Jet evaluation) and active at the candidate
// (a double evaluation) is held: its residual goes on below 0 as an
// equality's would, with the equality's derivative, until released; the other
// rows are clipped as before.
TEST(ResidualsTest, PenaltyHoldsTheRowsARejectedCandidateCrossed) {
  using J = ceres::Jet<double, 1>;
  Penalty penalty(ConstraintKind::kLowerBound, 3, 4.0);
  double r[3];
  penalty.TrackCrossings(true);
  J c_point[3] = {J(-0.5, 0), J(-0.2, 0), J(0.1, 0)}, r_point[3];
  for (J& c : c_point) c.v[0] = 1.0;
  penalty.Apply(c_point, r_point);  // the point: rows 0, 1 inactive, row 2 active
  const double c_candidate[3] = {-0.1, 0.3, 0.4};
  penalty.Apply(c_candidate, r);  // the candidate crossed row 1 only
  EXPECT_FALSE((Penalty(ConstraintKind::kLowerBound, 3).HoldCrossedRows()));  // not tracking
  ASSERT_TRUE(penalty.HoldCrossedRows());
  penalty.Apply(c_point, r_point);
  EXPECT_EQ(r_point[0].a, 0.0);
  EXPECT_EQ(r_point[0].v[0], 0.0);
  EXPECT_DOUBLE_EQ(r_point[1].a, 2.0 * -0.2);  // held: sqrt(rho) c below 0
  EXPECT_DOUBLE_EQ(r_point[1].v[0], 2.0);
  EXPECT_DOUBLE_EQ(r_point[2].a, 2.0 * 0.1);
  penalty.ReleaseRows();
  penalty.Apply(c_point, r_point);
  EXPECT_EQ(r_point[1].a, 0.0);
  EXPECT_EQ(r_point[1].v[0], 0.0);
  // A candidate that crosses nothing holds nothing; an equality block never
  // tracks.
  const double c_inside[3] = {-0.1, -0.1, 0.2};
  penalty.Apply(c_inside, r);
  EXPECT_FALSE(penalty.HoldCrossedRows());
  Penalty equality(ConstraintKind::kEquality, 1, 4.0);
  equality.TrackCrossings(true);
  EXPECT_FALSE(equality.HoldCrossedRows());
}

}  // namespace
}  // namespace biped
