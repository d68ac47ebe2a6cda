// Uses the installed biped library end to end: the mass matrix M(q) at the
// paper's pre-impact posture qf (eq. 1, Table 2); a small gait optimization
// (the paper's problem at N = 10 instead of 50, well under a second); then
// the experiments' gait (data/experiment_gait.flags written as options, N =
// 50, ~0.4 s) walked for 3 s by the receding horizon controller in the hybrid
// simulator, with the Poincare error to the gait at every impact.
// Exits non-zero if an optimization did not meet its tolerances or the robot
// fell.
#include <iostream>
#include <optional>

#include "biped/gait_problem.h"
#include "biped/model.h"
#include "biped/rhc_controller.h"
#include "biped/simulator.h"

namespace {

// Table 2 with the landing stated in continuous time: the problem of
// data/experiment_gait.flags (README, "The experiments' gait").
biped::GaitProblemOptions ExperimentsProblem() {
  biped::GaitProblemOptions o;
  o.clearance_on_interpolant = true;
  o.landing_height_m = 0.005;
  o.landing_slope_mps = 0.2;
  o.touchdown_speed_mps = 0.2;
  o.min_normal_force_n = 10.0;
  return o;
}

bool Valid(const biped::GaitProblemOptions& options) {
  if (const std::optional<biped::OptionError> error = options.Validate()) {
    std::cerr << "bad option " << error->field << ": " << error->message << "\n";
    return false;
  }
  return true;
}

}  // namespace

int main() {
  const biped::BipedModel model;  // Table 1
  const biped::Vec5<double> qf = biped::PaperPreImpactPosture(model);
  std::cout << "qf = " << qf.transpose() << "\n"
            << "M(qf) =\n" << model.MassMatrix(qf) << "\n";

  biped::GaitProblemOptions options;  // Table 2, but with N = 10
  options.num_intervals = 10;
  if (!Valid(options)) return 1;
  biped::GaitProblem problem(model, options);
  problem.InitializeByInterpolation();
  const biped::GaitSolveResult result = problem.Solve();
  std::cout << "gait at N = 10: " << (result.converged ? "converged" : "NOT converged")
            << " after " << result.stages.size() << " stages, " << result.total_iterations
            << " iterations\n"
            << "T = " << problem.duration_s() << " s, step length = " << problem.StepLength()
            << " m, J1 = " << problem.CostJ1() << "\n";
  if (!result.converged) return 1;

  const biped::GaitProblemOptions experiments = ExperimentsProblem();
  if (!Valid(experiments)) return 1;
  biped::GaitProblem walked(model, experiments);
  const biped::GaitSolveResult solved = walked.Solve();
  std::cout << "the experiments' gait: " << (solved.converged ? "converged" : "NOT converged")
            << " in " << solved.wall_time_s << " s, J1 = " << walked.CostJ1() << "\n";
  if (!solved.converged) return 1;
  const biped::Gait gait = walked.ToGait();

  // The working RHC (Tc = 30 ms, h = 1) from the gait's first state, stance
  // foot pinned (the paper's model), 3 s.
  biped::RhcController rhc(model, gait, biped::RhcOptions());
  biped::SimulationOptions simulation;
  simulation.duration_s = 3.0;
  simulation.fall.contact = biped::ContactModel::kPinned;
  biped::InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  const biped::SimulationResult run =
      biped::Simulate(simulation, start, start.state, &rhc);
  std::cout << "RHC, 3 s: " << (run.fell ? "fell" : "walked") << ", " << run.impacts.size()
            << " steps, Poincare error at each impact:";
  for (const biped::ImpactRecord& impact : run.impacts) std::cout << " " << impact.poincare_error;
  std::cout << "\n";
  return run.fell ? 1 : 0;
}
