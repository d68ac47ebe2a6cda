// The IPOPT formulation of the gait problem (biped/ipopt_gait_nlp.h) against
// GaitProblem's: the same cost and constraints at a guess, and IPOPT reaching
// GaitProblem's tolerances and Ceres' local minimum on a small problem.
// Built only when IPOPT is found.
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
  settings.hessian = hessian;
  const IpoptGaitResult result = SolveGaitWithIpopt(model, settings, &problem);
  EXPECT_TRUE(result.solved) << result.status;
  EXPECT_EQ(result.num_variables, 10 * kSmallN + 11);
  // GaitProblem's own measure of IPOPT's solution.
  EXPECT_TRUE(problem.WithinTolerances(problem.Violations()));
  EXPECT_EQ(problem.Violations().u_box, 0.0);
  EXPECT_NEAR(problem.CostJ1(), ceres_problem.CostJ1(), 1e-4 * ceres_problem.CostJ1());
}

TEST(IpoptGaitNlpTest, DifferencedHessianReachesCeresMinimumToTheTolerances) {
  ExpectSameMinimumAsCeres(IpoptHessian::kDifferencedJets);
}

TEST(IpoptGaitNlpTest, LimitedMemoryReachesCeresMinimumToTheTolerances) {
  ExpectSameMinimumAsCeres(IpoptHessian::kLimitedMemory);
}

}  // namespace
}  // namespace biped
