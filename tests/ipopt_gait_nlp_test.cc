// The IPOPT formulation of the gait problem (biped/ipopt_gait_nlp.h) against
// GaitProblem's: the same cost and constraints at a guess, and IPOPT reaching
// GaitProblem's tolerances and Ceres' local minimum on a small problem.
// Built only when IPOPT is found.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "biped/gait_problem.h"
#include "biped/ipopt_gait_nlp.h"
#include "gtest/gtest.h"

namespace biped {
namespace {

// N = 10 solves in a fraction of a second with either solver.
constexpr int kSmallN = 10;

GaitProblemOptions SmallProblem() {
  GaitProblemOptions o;
  o.num_intervals = kSmallN;
  return o;
}

TEST(IpoptGaitNlpTest, EvaluatesTheSameCostAndConstraintsAsGaitProblem) {
  const BipedModel model;
  GaitProblem problem(model, SmallProblem());
  // Off the interpolation, so that every family is violated somewhere.
  GuessPerturbation perturbation;  // q +-0.05 rad, u +-10 N*m, T +-10 %
  perturbation.seed = 3;
  problem.PerturbGuess(perturbation);
  const GaitNlpEvaluation nlp = EvaluateGaitNlp(model, problem);
  const ConstraintViolations v = problem.Violations();
  // Same functors, same doubles: equal but for the dynamics rows' scaling.
  constexpr double kRoundOff = 1e-12;
  EXPECT_NEAR(nlp.objective, problem.CostJ1(), kRoundOff * problem.CostJ1());
  EXPECT_GT(v.dynamics_nm(), 0.0);
  EXPECT_NEAR(nlp.dynamics_nm, v.dynamics_nm(), kRoundOff * v.dynamics_nm());
  // Eq. 21's position half is zero by construction (q(0), q(N) fixed).
  EXPECT_EQ(nlp.periodicity, v.periodicity());
  EXPECT_EQ(nlp.joint_rate_radps, v.joint_rate_radps());
  EXPECT_EQ(nlp.foot_height_m, v.foot_height_m());
}

void ExpectSameMinimumAsCeres(IpoptHessian hessian) {
  const BipedModel model;
  GaitProblem ceres_problem(model, SmallProblem());
  ASSERT_TRUE(ceres_problem.Solve().converged);

  GaitProblem problem(model, SmallProblem());
  IpoptGaitSettings settings;
  EXPECT_EQ(settings.hessian, IpoptHessian::kExact);  // the default
  settings.hessian = hessian;
  const IpoptGaitResult result = SolveGaitWithIpopt(model, settings, &problem);
  EXPECT_TRUE(result.solved) << result.status;
  EXPECT_EQ(result.num_variables, 10 * kSmallN + 11);
  // GaitProblem's own measure of IPOPT's solution.
  EXPECT_TRUE(problem.WithinTolerances(problem.Violations()));
  EXPECT_EQ(problem.Violations().u_box, 0.0);
  EXPECT_NEAR(problem.CostJ1(), ceres_problem.CostJ1(), 1e-4 * ceres_problem.CostJ1());
}

// A point off the interpolation (every family's second derivatives at
// work), and multipliers of either sign and IPOPT's magnitude on every row.
struct LagrangianPoint {
  std::vector<double> x, lambda;
  double obj_factor = 0.0;
};

LagrangianPoint RandomPoint(const GaitNlpDerivatives& nlp, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  LagrangianPoint p;
  p.x = nlp.start();
  p.lambda.resize(nlp.num_constraints());
  for (double& l : p.lambda) l = 10.0 * uniform(random);
  p.obj_factor = 0.5 + 0.5 * std::abs(uniform(random));
  return p;
}

GaitNlpDerivatives PerturbedNlp(const BipedModel& model, unsigned seed) {
  GaitProblem problem(model, SmallProblem());
  GuessPerturbation perturbation;
  perturbation.seed = seed;
  problem.PerturbGuess(perturbation);
  return GaitNlpDerivatives(model, problem);
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (const double e : v) m = std::max(m, std::abs(e));
  return m;
}

TEST(IpoptGaitNlpTest, ExactHessianMatchesTheDifferencedOneAtRandomPoints) {
  const BipedModel model;
  for (const unsigned seed : {1u, 2u, 3u}) {
    const GaitNlpDerivatives nlp = PerturbedNlp(model, seed);
    const LagrangianPoint p = RandomPoint(nlp, seed);
    const std::vector<double> exact =
        nlp.LagrangianHessian(IpoptHessian::kExact, p.x, p.obj_factor, p.lambda);
    const std::vector<double> differenced =
        nlp.LagrangianHessian(IpoptHessian::kDifferencedJets, p.x, p.obj_factor, p.lambda);
    const double scale = MaxAbs(exact);
    ASSERT_GT(scale, 0.0);
    const int n = nlp.num_variables();
    double worst = 0.0;
    int nonzero = 0;
    for (int i = 0; i < n * n; ++i) {
      worst = std::max(worst, std::abs(exact[i] - differenced[i]));
      nonzero += exact[i] != 0.0;
    }
    // Forward differences of exact gradients: ~1e-8 relative error per
    // block (ipopt_gait_nlp.cc), summed over the blocks of an entry.
    EXPECT_LT(worst, 1e-6 * scale) << "seed " << seed << ", largest entry " << scale;
    EXPECT_GT(nonzero, n);  // more than a diagonal
  }
}

TEST(IpoptGaitNlpTest, ExactHessianMatchesCentralDifferencesOfTheGradient) {
  const BipedModel model;
  const GaitNlpDerivatives nlp = PerturbedNlp(model, 4);
  const LagrangianPoint p = RandomPoint(nlp, 4);
  const std::vector<double> exact =
      nlp.LagrangianHessian(IpoptHessian::kExact, p.x, p.obj_factor, p.lambda);
  const double scale = MaxAbs(exact);
  const int n = nlp.num_variables();
  double worst = 0.0;
  int checked = 0;
  for (int k = 0; k < n; ++k) {
    if (nlp.fixed(k)) continue;
    // Central differences: O(h^2) truncation, O(eps / h) round-off.
    const double h = 1e-5 * std::max(1.0, std::abs(p.x[k]));
    std::vector<double> plus = p.x, minus = p.x;
    plus[k] += h;
    minus[k] -= h;
    const std::vector<double> gp = nlp.LagrangianGradient(plus, p.obj_factor, p.lambda);
    const std::vector<double> gm = nlp.LagrangianGradient(minus, p.obj_factor, p.lambda);
    for (int i = 0; i < n; ++i) {
      if (nlp.fixed(i)) continue;
      const double column = (gp[i] - gm[i]) / (plus[k] - minus[k]);
      worst = std::max(worst, std::abs(column - exact[static_cast<size_t>(i) * n + k]));
    }
    ++checked;
  }
  EXPECT_GT(checked, n / 2);
  // Measured 3e-10 relative (the differences' own error).
  EXPECT_LT(worst, 1e-8 * scale) << "largest entry " << scale;
}

TEST(IpoptGaitNlpTest, ExactHessianFallsBackToDifferencesForBlocksWithoutSecondOrder) {
  const BipedModel model;
  GaitProblem problem(model, SmallProblem());
  GuessPerturbation perturbation;
  perturbation.seed = 5;
  problem.PerturbGuess(perturbation);
  const GaitNlpDerivatives with(model, problem);
  const GaitNlpDerivatives without(model, problem, /*second_order=*/false);
  const LagrangianPoint p = RandomPoint(with, 5);
  const std::vector<double> differenced =
      with.LagrangianHessian(IpoptHessian::kDifferencedJets, p.x, p.obj_factor, p.lambda);
  // The same arithmetic as the differenced option, to the bit.
  EXPECT_EQ(without.LagrangianHessian(IpoptHessian::kExact, p.x, p.obj_factor, p.lambda),
            differenced);
  EXPECT_NE(with.LagrangianHessian(IpoptHessian::kExact, p.x, p.obj_factor, p.lambda),
            differenced);
}

TEST(IpoptGaitNlpTest, ExactHessianReachesCeresMinimumToTheTolerances) {
  ExpectSameMinimumAsCeres(IpoptHessian::kExact);
}

TEST(IpoptGaitNlpTest, DifferencedHessianReachesCeresMinimumToTheTolerances) {
  ExpectSameMinimumAsCeres(IpoptHessian::kDifferencedJets);
}

TEST(IpoptGaitNlpTest, LimitedMemoryReachesCeresMinimumToTheTolerances) {
  ExpectSameMinimumAsCeres(IpoptHessian::kLimitedMemory);
}

}  // namespace
}  // namespace biped
