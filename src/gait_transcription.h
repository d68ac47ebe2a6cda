// The transcription of the gait problem (§3.1, eq. 11-26): which functor of
// residuals/ reads which decision variables.  Built once from the options by
// one small maker per family (gait_transcription.cc); it is the only place
// that knows the stencils (the ghost node q(-1), the backward difference at
// j = N) and the node ranges.  Everything else iterates it: GaitProblem's
// Ceres blocks, its multiplier updates and violation report, and the IPOPT
// rows (ipopt_gait_nlp.cc).  Private to the library.
//
// Decision variables: q(j), j = -1..N (q(-1) the ghost node of eq. 13 at
// j = 0; q(0) = R qf and q(N) = qf are constants, eq. 20-21), u(j),
// j = 0..N-1, and the step duration T.
#ifndef BIPED_SRC_GAIT_TRANSCRIPTION_H_
#define BIPED_SRC_GAIT_TRANSCRIPTION_H_

#include <functional>
#include <memory>
#include <vector>

#include "biped/gait_problem.h"
#include "biped/model.h"
#include "ceres/cost_function.h"
#include "residuals/constraint.h"
#include "residuals/penalty.h"

namespace biped {

class SecondOrderFunction;  // hessian_jet.h

// One decision variable block: q(node), u(node) or T.
struct GaitVariable {
  enum class Kind { kJointAngles, kTorques, kDuration };
  Kind kind;
  int node;  // unused for kDuration
  int size() const { return kind == Kind::kDuration ? 1 : kNumJoints; }
};
inline GaitVariable QVar(int j) { return {GaitVariable::Kind::kJointAngles, j}; }
inline GaitVariable UVar(int j) { return {GaitVariable::Kind::kTorques, j}; }
inline GaitVariable TVar() { return {GaitVariable::Kind::kDuration, 0}; }

// One term of eq. 15: a cost functor at one node.  J1 = sum r^T r.
struct CostBlock {
  std::vector<GaitVariable> variables;  // in the functor's parameter order
  std::shared_ptr<ceres::CostFunction> cost;
  // r and its exact first and second derivatives (hessian_jet.h), for a
  // solver that takes the Hessian of the Lagrangian (IPOPT); may be null.
  std::shared_ptr<const SecondOrderFunction> second_order;
};

// One constraint functor at some nodes (residuals/constraint.h).
struct ConstraintBlock {
  ConstraintFamily family;
  ConstraintKind kind;
  int node;                             // the node it is enforced at (for messages)
  std::vector<GaitVariable> variables;  // in the functor's parameter order
  std::vector<double> lower, upper;     // the bounds of its values
  std::shared_ptr<ceres::CostFunction> values;  // v(x) and its Jacobian
  // v(x) and its exact first and second derivatives (hessian_jet.h).
  std::shared_ptr<const SecondOrderFunction> second_order;
  // The residual block Ceres minimizes in its place: Penalized<C>.
  std::function<ceres::CostFunction*(const Penalty*)> penalized;
  // The values are the variable itself (the q box): IPOPT takes the block as
  // bounds on that variable, not as rows.
  bool bounds_a_variable = false;
  // The first values depend only on the variables the formulation holds
  // constant (eq. 21's positions, on q(0) = R qf and q(N) = qf): zero by
  // construction.  A solver that takes the constants out of the problem
  // (IPOPT) drops their rows, whose Jacobian would be identically zero.
  int leading_constant_values = 0;
  // Parameter blocks the values are affine in with a constant slope (the
  // dynamics in u(j)): they add nothing to a Hessian.
  std::vector<int> affine_parameters;

  int num_values() const { return static_cast<int>(lower.size()); }
  int num_rows() const { return NumConstraintRows(kind, num_values()); }
  // The rows c(x) (residuals/constraint.h) at the variables' values.
  std::vector<double> Rows(const double* const* parameters) const;
};

// A box on a decision variable that every solver imposes as bounds (eq. 19,
// 23).  Entries with lower = upper are constants (u1 = 0 in Table 2).
struct VariableBounds {
  GaitVariable variable;
  std::vector<double> lower, upper;
};

struct GaitTranscription {
  std::vector<CostBlock> costs;
  std::vector<ConstraintBlock> constraints;
  std::vector<VariableBounds> bounds;
  // The makers ran in the order constraints[0, constraints_before_costs),
  // costs, the other constraints.  A solver that adds the blocks in that
  // order sums every cost, gradient and normal equation in the same order
  // (the committed gaits are that order's round-off).
  int constraints_before_costs = 0;
};

GaitTranscription TranscribeGaitProblem(const BipedModel& model,
                                        const GaitProblemOptions& options);

// The largest violation a family may keep at a solution (its unit).
double FamilyTolerance(const GaitProblemOptions& options, ConstraintFamily family);

}  // namespace biped

#endif  // BIPED_SRC_GAIT_TRANSCRIPTION_H_
