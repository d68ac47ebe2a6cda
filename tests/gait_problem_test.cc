// End-to-end tests of the gait optimization: the paper's problem (Table 2,
// N = 50) from the plain interpolation and from perturbed guesses.
#include <cmath>
#include <vector>

#include "biped/gait_problem.h"
#include "gait_checks.h"
#include "gtest/gtest.h"

namespace biped {
namespace {

void ExpectSolvedToTolerances(const GaitProblem& problem, const GaitSolveResult& result) {
  ASSERT_TRUE(result.converged);
  const ConstraintViolations v = problem.Violations();
  const GaitProblemOptions& o = problem.options();
  EXPECT_LE(v.dynamics_nm, o.dynamics_tolerance_nm);
  EXPECT_LE(v.periodicity, o.periodicity_tolerance);
  EXPECT_LE(v.final_posture, o.periodicity_tolerance);
  EXPECT_LE(v.joint_rate_radps, o.inequality_tolerance);
  EXPECT_LE(v.clearance_m, o.inequality_tolerance);
  EXPECT_LE(v.foot_below_ground_m, o.inequality_tolerance);
  EXPECT_LE(v.q_box, o.inequality_tolerance);
  EXPECT_EQ(v.u_box, 0.0);
  EXPECT_TRUE(problem.Validity().Holds());
}

TEST(GaitProblemTest, SolvesThePaperProblemFromTheInterpolation) {
  const BipedModel model;
  GaitProblem problem(model, GaitProblemOptions());
  const GaitSolveResult result = problem.Solve();
  ExpectSolvedToTolerances(problem, result);
  // The file it would write passes the same checks as the committed one.
  testing::ExpectGaitObeysTheModel(problem.ToGait(), problem.options().qf, 0.05);
  // A walking gait near the requested speed (the speed term is a cost, not a
  // constraint, so only roughly).
  EXPECT_NEAR(problem.StepLength() / problem.duration_s(), 0.5, 0.05);
}

TEST(GaitProblemTest, ConvergesFromPerturbedGuessesToTheSameCost) {
  const BipedModel model;
  std::vector<double> costs;
  for (unsigned seed = 0; seed < 5; ++seed) {
    GaitProblem problem(model, GaitProblemOptions());
    problem.PerturbGuess(seed, 0.05, 10.0, 0.1);
    const GaitSolveResult result = problem.Solve();
    ExpectSolvedToTolerances(problem, result);
    costs.push_back(problem.CostJ1());
  }
  for (double c : costs) EXPECT_NEAR(c, costs[0], 1e-4 * costs[0]);
}

TEST(GaitProblemTest, StopsWithoutConvergingWhenStagesRunOut) {
  const BipedModel model;
  GaitProblemOptions options;
  options.max_stages = 1;
  GaitProblem problem(model, options);
  const GaitSolveResult result = problem.Solve();
  EXPECT_FALSE(result.converged);
  EXPECT_EQ(result.stages.size(), 1u);
  EXPECT_FALSE(problem.WithinTolerances(problem.Violations()));
}

TEST(GaitProblemTest, OptionsAreValidated) {
  GaitProblemOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.num_intervals = 7;
  EXPECT_NE(o.Validate().find("even"), std::string::npos);
  o = GaitProblemOptions();
  o.epsilon = 1.0;
  EXPECT_NE(o.Validate().find("epsilon"), std::string::npos);
  o = GaitProblemOptions();
  o.state_bounds.q_min(2) = 1.0;
  EXPECT_NE(o.Validate().find("q_min(3)"), std::string::npos);
}

}  // namespace
}  // namespace biped
