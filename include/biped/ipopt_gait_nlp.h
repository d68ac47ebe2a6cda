// The gait problem of GaitProblem (the paper's §3.1, eq. 11-26) as a
// constrained NLP for IPOPT, to compare the two solvers on the same problem
// (tools/bench/bench_ipopt).  Built only when IPOPT is found (library biped_ipopt).
//
// The same transcription (src/gait_transcription.h), the same variables and
// functors:
//
//   x = (q(-1), ..., q(N), u(0), ..., u(N-1), T),   n = 10 N + 11
//
//   min  J1 = sum over the cost blocks of r^T r       eq. 15-16
//   s.t. lower <= v(x) <= upper for each constraint    eq. 18, 21, 22, 24:
//        block's values, one row per value, scaled     one row each
//        by the block family's tolerance
//        q_min <= q(j) <= q_max                        eq. 22: variable bounds
//        u_min <= u(j) <= u_max, T_min <= T <= T_max   eq. 19, 23: variable bounds
//        q(0) = R qf, q(N) = qf                        eq. 20-21: fixed variables
//
// Every row's Jacobian comes from the functor's autodiff.  The rows that read
// only the fixed q(0), q(N) (eq. 21's position half) are dropped: IPOPT takes
// fixed variables out as parameters, so those rows would be identically zero
// with a zero Jacobian, rank-deficient for nothing; GaitProblem::Violations()
// still measures them at IPOPT's solution.
#ifndef BIPED_IPOPT_GAIT_NLP_H_
#define BIPED_IPOPT_GAIT_NLP_H_

#include <memory>
#include <string>
#include <vector>

#include "biped/gait_problem.h"
#include "biped/model.h"

namespace biped {

enum class IpoptHessian {
  // The Lagrangian's exact Hessian: each block's second derivatives by
  // second-order forward-mode autodiff of its functor (src/hessian_jet.h),
  // sigma grad^2 f + sum_i lambda_i grad^2 c_i assembled into IPOPT's lower
  // triangle; a cost term r^T r contributes 2 (J^T J + sum_k r_k grad^2 r_k).
  // A block without second-order functor (or with more varying columns than
  // the jet holds) falls back to kDifferencedJets.  The entries of fixed
  // variables (q(0), q(N), u1) are left zero: IPOPT takes those variables out
  // as parameters (fixed_variable_treatment make_parameter, its default), so
  // IPOPT's own second-order derivative_test lists them, and only them
  // (the others to its 1e-4 finite-difference accuracy, N = 10).
  kExact,
  // The Lagrangian's Hessian by forward differences of the exact (Jet)
  // gradients of each block, ~1e-8 relative error.
  kDifferencedJets,
  kLimitedMemory,  // IPOPT's L-BFGS (hessian_approximation limited-memory)
};

// What IPOPT is given.  The defaults are IPOPT's own except where a comment
// says why.
struct IpoptGaitSettings {
  IpoptHessian hessian = IpoptHessian::kExact;
  int lbfgs_memory = 6;       // limited_memory_max_history (IPOPT's default)
  // mu_strategy: "adaptive" (Nocedal-Waechter-Waltz) or IPOPT's default
  // "monotone" (Fiacco-McCormick).
  std::string mu_strategy = "adaptive";
  double tol = 1e-8;          // IPOPT's overall (scaled) NLP error, its default
  int max_iterations = 3000;  // max_iter
  int print_level = 0;        // IPOPT's own output on stdout, 0..12
  // IPOPT's bound_relax_factor; its default 1e-8 relaxes every bound by that
  // (relative) amount, and at the end IPOPT projects x back into the original
  // bounds (honor_original_bounds): a knee on its bound moves by ~1e-8 rad,
  // which through qdd = (q(j+1) - 2 q(j) + q(j-1)) / dt^2 (eq. 14) breaks the
  // dynamics by ~1e-4 N*m (measured, N = 10), far above their tolerance.
  // 0: no relaxation, IPOPT stays inside the box.
  double bound_relax_factor = 0.0;
  // IPOPT's derivative checker: "none", "first-order", "second-order".
  std::string derivative_test = "none";
  // IPOPT's print_timing_statistics: its own breakdown of the solve's time
  // (function evaluations, the linear solver, ...) on stdout at the end;
  // raises print_level to 3 (IPOPT's summary) if below.
  bool print_timing_statistics = false;
};

struct IpoptGaitResult {
  bool solved = false;  // IPOPT reports Solve_Succeeded
  std::string status;   // IPOPT's return status, readable
  int iterations = 0;
  double wall_time_s = 0.0;        // IPOPT's OptimizeTNLP, all included
  double evaluation_time_s = 0.0;  // of it, in our callbacks (f, g, derivatives)
  double hessian_time_s = 0.0;     // of that, in the Hessian
  int num_variables = 0;           // n, fixed ones included
  int num_constraints = 0;         // m
};

// Solves the NLP with IPOPT from the problem's current variables (e.g. the
// plain interpolation of a fresh GaitProblem) and writes IPOPT's final point
// back into the problem (GaitProblem::SetVariables), so that Violations() and
// CostJ1() measure it.  The tolerances are GaitProblem's: IPOPT's
// constr_viol_tol is the smallest of them and each family's rows are scaled
// by that over the family's own tolerance (the dynamics rows by 1e-8 / 1e-6),
// so that IPOPT's feasibility test is exactly GaitProblem's.
IpoptGaitResult SolveGaitWithIpopt(const BipedModel& model, const IpoptGaitSettings& settings,
                                   GaitProblem* problem);

// The NLP evaluated at the problem's current variables, as IPOPT would see it
// (row scaling undone): for checking the formulation against GaitProblem's.
struct GaitNlpEvaluation {
  double objective = 0.0;        // J1
  double dynamics_nm = 0.0;      // max |row| of eq. 18
  double periodicity = 0.0;      // max |row| of eq. 21's velocity half
  double joint_rate_radps = 0.0;  // how far any qd(j) leaves its box
  double foot_height_m = 0.0;    // max(0, h_min(j) - p2v(j))
};
GaitNlpEvaluation EvaluateGaitNlp(const BipedModel& model, const GaitProblem& problem);

// The NLP's derivatives at any x, as IPOPT is given them (its scaled rows),
// for checking them against each other and against differences (tests).
// x is IPOPT's variable vector (ipopt_gait_nlp.h's order); the Lagrangian is
// L = obj_factor J1 + lambda^T g(x).
class GaitNlpDerivatives {
 public:
  // second_order false: kExact as if no block had a second-order functor
  // (the fallback to differences, for testing it).
  GaitNlpDerivatives(const BipedModel& model, const GaitProblem& problem,
                     bool second_order = true);
  ~GaitNlpDerivatives();

  int num_variables() const;
  int num_constraints() const;
  // x of the problem's variables (the NLP's start).
  const std::vector<double>& start() const;
  // q(0), q(N) and single-valued torques: IPOPT takes them out as parameters.
  bool fixed(int k) const;
  // grad_x L, n entries.
  std::vector<double> LagrangianGradient(const std::vector<double>& x, double obj_factor,
                                         const std::vector<double>& lambda) const;
  // grad_x^2 L by `hessian` (not kLimitedMemory), dense n x n row-major,
  // both triangles; the rows and columns of fixed variables are zero (IPOPT
  // never reads them).
  std::vector<double> LagrangianHessian(IpoptHessian hessian, const std::vector<double>& x,
                                        double obj_factor,
                                        const std::vector<double>& lambda) const;

 private:
  struct Nlps;
  std::unique_ptr<Nlps> nlps_;
};

}  // namespace biped

#endif  // BIPED_IPOPT_GAIT_NLP_H_
