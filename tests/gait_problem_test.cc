// End-to-end tests of the gait optimization: the paper's problem (Table 2,
// N = 50) from the plain interpolation and from perturbed guesses.
#include <cmath>
#include <limits>
#include <optional>
#include <string>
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
  EXPECT_LE(v.dynamics_nm(), o.dynamics_tolerance_nm);
  EXPECT_LE(v.periodicity(), o.periodicity_tolerance);
  EXPECT_LE(v.final_posture, o.periodicity_tolerance);
  EXPECT_LE(v.joint_rate_radps(), o.inequality_tolerance);
  EXPECT_LE(v.clearance_m, o.inequality_tolerance);
  EXPECT_LE(v.foot_height_m(), o.inequality_tolerance);
  EXPECT_LE(v.q_box(), o.inequality_tolerance);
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

// Holding the inequality rows a rejected step crossed (hold_crossed_rows)
// reaches the default solve's optimum on the paper's problem in fewer
// iterations (measured 249 against 356; README, "Speed").
TEST(GaitProblemTest, HoldingCrossedRowsReachesTheSameOptimumInFewerIterations) {
  const BipedModel model;
  GaitProblem plain(model, GaitProblemOptions());
  const GaitSolveResult plain_result = plain.Solve();
  ASSERT_TRUE(plain_result.converged);
  GaitProblemOptions o;
  o.hold_crossed_rows = true;
  GaitProblem held(model, o);
  const GaitSolveResult result = held.Solve();
  ExpectSolvedToTolerances(held, result);
  EXPECT_NEAR(held.CostJ1(), plain.CostJ1(), 1e-8 * plain.CostJ1());
  EXPECT_LT(result.total_iterations, plain_result.total_iterations);
  int stage_iterations = 0;
  for (const StageReport& stage : result.stages) {
    stage_iterations += static_cast<int>(stage.summary.iterations.size()) - 1;
    // A stage's summary sums its solves (Ceres' -1, "not measured", never).
    EXPECT_GE(stage.summary.jacobian_evaluation_time_in_seconds, 0.0) << stage.stage;
    EXPECT_GE(stage.summary.linear_solver_time_in_seconds, 0.0) << stage.stage;
    EXPECT_GE(stage.summary.num_jacobian_evaluations, 1) << stage.stage;
  }
  EXPECT_EQ(stage_iterations, result.total_iterations);
  testing::ExpectGaitObeysTheModel(held.ToGait(), o.qf, 0.05);
}

// A guess from a gait on the same grid is that gait's variables (the
// interpolant passes through the nodes; eq. 13 gives back the ghost node), and
// from a coarser grid the solve converges (README, "Robustness").
TEST(GaitProblemTest, StartsFromAnotherGridsGait) {
  const BipedModel model;
  GaitProblemOptions o;
  o.num_intervals = 10;
  GaitProblem solved(model, o);
  ASSERT_TRUE(solved.Solve().converged);
  GaitProblem again(model, o);
  again.InitializeFromGait(solved.ToGait());
  const GaitVariables a = solved.Variables(), b = again.Variables();
  // Up to the q box's tolerance: the solution may leave the box by that
  // much (a penalty), the guess is projected into it.
  for (size_t j = 0; j < a.q.size(); ++j) {
    EXPECT_LE((a.q[j] - b.q[j]).cwiseAbs().maxCoeff(), o.inequality_tolerance)
        << "q(" << int(j) - 1 << ")";
  }
  for (size_t j = 0; j < a.u.size(); ++j) {
    EXPECT_LT((a.u[j] - b.u[j]).cwiseAbs().maxCoeff(), 1e-9) << "u(" << j << ")";
  }
  EXPECT_EQ(a.duration_s, b.duration_s);
  o.num_intervals = 20;
  GaitProblem finer(model, o);
  finer.InitializeFromGait(solved.ToGait());
  ExpectSolvedToTolerances(finer, finer.Solve());
}

// A solve restarted from its own solution and continuation state (weights
// and multipliers) is already at the end: it stays at that J1 and takes far
// fewer iterations than the cold solve; restarted from the solution alone
// (soft weights, zero multipliers), the continuation walks away first.
TEST(GaitProblemTest, RestartsFromItsOwnPenaltyStateWhereItEnded) {
  const BipedModel model;
  GaitProblemOptions o;
  o.num_intervals = 10;
  GaitProblem cold(model, o);
  const GaitSolveResult cold_result = cold.Solve();
  ASSERT_TRUE(cold_result.converged);
  const GaitPenaltyState state = cold.PenaltyState();
  EXPECT_EQ(state.num_intervals, 10);
  EXPECT_GT(state.rho[kDynamics], o.initial_rho[kDynamics]);  // the continuation raised it

  GaitProblem warm(model, o);
  warm.SetVariables(cold.Variables());
  warm.SetPenaltyState(state);
  const GaitPenaltyState copied = warm.PenaltyState();
  EXPECT_EQ(copied.rho, state.rho);
  EXPECT_EQ(copied.multipliers, state.multipliers);
  const GaitSolveResult warm_result = warm.Solve();
  ExpectSolvedToTolerances(warm, warm_result);
  EXPECT_NEAR(warm.CostJ1(), cold.CostJ1(), 1e-9 * cold.CostJ1());
  EXPECT_LT(warm_result.total_iterations, cold_result.total_iterations / 4);

  GaitProblem alone(model, o);
  alone.SetVariables(cold.Variables());
  const GaitSolveResult alone_result = alone.Solve();
  ASSERT_TRUE(alone_result.converged);
  EXPECT_GT(alone_result.total_iterations, warm_result.total_iterations);
}

TEST(GaitProblemTest, PenaltyStateOfAnotherGridIsRejected) {
  const BipedModel model;
  GaitProblemOptions o;
  o.num_intervals = 10;
  GaitProblem ten(model, o);
  o.num_intervals = 12;
  GaitProblem twelve(model, o);
  EXPECT_DEATH(twelve.SetPenaltyState(ten.PenaltyState()), "another grid");
}

TEST(GaitProblemTest, ConvergesFromPerturbedGuessesToTheSameCost) {
  const BipedModel model;
  std::vector<double> costs;
  for (unsigned seed = 0; seed < 5; ++seed) {
    GaitProblem problem(model, GaitProblemOptions());
    GuessPerturbation perturbation;  // q +-0.05 rad, u +-10 N*m, T +-10 %
    perturbation.seed = seed;
    problem.PerturbGuess(perturbation);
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

TEST(GaitProblemTest, OptionsAreValidatedNamingTheField) {
  EXPECT_FALSE(GaitProblemOptions().Validate());
  auto field_of = [](const GaitProblemOptions& o) {
    const std::optional<OptionError> error = o.Validate();
    return error ? error->field : std::string("(valid)");
  };
  GaitProblemOptions o;
  o.num_intervals = 7;
  EXPECT_EQ(field_of(o), "num_intervals");
  EXPECT_NE(o.Validate()->message.find("even"), std::string::npos);
  o = GaitProblemOptions();
  o.num_intervals = 2002;
  EXPECT_EQ(field_of(o), "num_intervals");
  o = GaitProblemOptions();
  o.epsilon = 1.0;
  EXPECT_EQ(field_of(o), "epsilon");
  o = GaitProblemOptions();
  o.state_bounds.q_min(2) = 1.0;
  EXPECT_EQ(field_of(o), "q_min");
  EXPECT_NE(o.Validate()->message.find("q_min(3)"), std::string::npos);
  o = GaitProblemOptions();
  o.landing_height_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(o), "landing_height_m");
  o = GaitProblemOptions();
  o.landing_height_m = 0.005;  // a height on the interpolant, which is off
  EXPECT_EQ(field_of(o), "landing_height_m");
  o.clearance_on_interpolant = true;  // and without a slope
  EXPECT_EQ(field_of(o), "landing_slope_mps");
  o.landing_slope_mps = 0.2;
  EXPECT_FALSE(o.Validate());
  o.touchdown_speed_mps = -0.1;
  EXPECT_EQ(field_of(o), "touchdown_speed_mps");
  o = GaitProblemOptions();
  o.min_normal_force_n = std::nan("");
  EXPECT_EQ(field_of(o), "min_normal_force_n");
  o = GaitProblemOptions();
  o.wr = std::nan("");
  EXPECT_EQ(field_of(o), "wr");
  GuessPerturbation p;
  EXPECT_FALSE(p.Validate());
  p.q_rad = std::nan("");
  EXPECT_EQ(p.Validate()->field, "q_rad");
}

}  // namespace
}  // namespace biped
