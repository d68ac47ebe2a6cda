// Uses the installed biped library: the mass matrix M(q) at the paper's
// pre-impact posture qf (eq. 1, Table 2), then a small gait optimization
// (N = 10 instead of the paper's 50, so that it takes well under a second).
// Exits non-zero if the optimization did not meet its tolerances.
#include <iostream>
#include <optional>

#include "biped/gait_problem.h"
#include "biped/model.h"

int main() {
  const biped::BipedModel model;  // Table 1
  const biped::Vec5<double> qf = biped::PaperPreImpactPosture(model);
  std::cout << "qf = " << qf.transpose() << "\n"
            << "M(qf) =\n" << model.MassMatrix(qf) << "\n";

  biped::GaitProblemOptions options;  // Table 2, but with N = 10
  options.num_intervals = 10;
  if (const std::optional<biped::OptionError> error = options.Validate()) {
    std::cerr << "bad option " << error->field << ": " << error->message << "\n";
    return 1;
  }
  biped::GaitProblem problem(model, options);
  problem.InitializeByInterpolation();
  const biped::GaitSolveResult result = problem.Solve();
  std::cout << "gait at N = 10: " << (result.converged ? "converged" : "NOT converged")
            << " after " << result.stages.size() << " stages, " << result.total_iterations
            << " iterations\n"
            << "T = " << problem.duration_s() << " s, step length = " << problem.StepLength()
            << " m, J1 = " << problem.CostJ1() << "\n";
  return result.converged ? 0 : 1;
}
