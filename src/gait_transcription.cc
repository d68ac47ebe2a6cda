#include "gait_transcription.h"

#include <utility>

#include "glog/logging.h"
#include "hessian_jet.h"
#include "residuals/box_constraint.h"
#include "residuals/discretization.h"
#include "residuals/dynamics_constraint.h"
#include "residuals/friction_cost.h"
#include "residuals/interpolated_foot_height_constraint.h"
#include "residuals/joint_rate_constraint.h"
#include "residuals/normal_force_constraint.h"
#include "residuals/periodicity_constraint.h"
#include "residuals/speed_cost.h"
#include "residuals/swing_foot_height_constraint.h"
#include "residuals/torque_cost.h"
#include "residuals/touchdown_velocity_constraint.h"

namespace biped {
namespace {

// A block of constraint functor C at the given variables.
template <typename C>
ConstraintBlock MakeBlock(ConstraintFamily family, int node, const C& functor,
                          std::vector<GaitVariable> variables) {
  ConstraintBlock block;
  block.family = family;
  block.kind = C::kKind;
  block.node = node;
  block.variables = std::move(variables);
  block.lower.assign(functor.lower().begin(), functor.lower().end());
  block.upper.assign(functor.upper().begin(), functor.upper().end());
  block.values.reset(CreateAutoDiff(new C(functor)));
  block.second_order = MakeSecondOrder(functor);
  block.penalized = [functor](const Penalty* penalty) {
    return Penalized<C>::Create(functor, penalty);
  };
  return block;
}

// A cost block of functor F at the given variables.
template <typename F>
CostBlock MakeCost(const F& functor, std::vector<GaitVariable> variables) {
  CostBlock block;
  block.variables = std::move(variables);
  block.cost.reset(CreateAutoDiff(new F(functor)));
  block.second_order = MakeSecondOrder(functor);
  return block;
}

// eq. 15-16 at j = 0..N-1: the torque, speed and friction terms of node j,
// each weighted by w_j(T) = eps^(j T / N) (T / N) / (1 - eps^T).
void MakeCosts(const BipedModel& model, const GaitProblemOptions& o, GaitTranscription* t) {
  const int n = o.num_intervals;
  for (int j = 0; j < n; ++j) {
    const NodeWeight w(j, n, o.epsilon, NodeWeight::Horizon::kInfinite);
    t->costs.push_back(MakeCost(TorqueCost(w, o.wu), {UVar(j), TVar()}));
    t->costs.push_back(MakeCost(SpeedCost(&model, n, w, o.wv, o.vd_mps),
                                {QVar(j - 1), QVar(j), QVar(j + 1), TVar()}));
    t->costs.push_back(MakeCost(FrictionCost(&model, n, w, o.wr),
                                {QVar(j - 1), QVar(j), QVar(j + 1), TVar()}));
  }
}

// The q box (eq. 22) at the free nodes 1..N-1 (q(-1) is a ghost, not a
// state; q(0) and q(N) are constants inside the box).
void MakeJointLimits(const GaitProblemOptions& o, GaitTranscription* t) {
  const BoxConstraint box(o.state_bounds.q_min, o.state_bounds.q_max);
  for (int j = 1; j < o.num_intervals; ++j) {
    ConstraintBlock block = MakeBlock(kJointLimit, j, box, {QVar(j)});
    block.bounds_a_variable = true;
    t->constraints.push_back(std::move(block));
  }
}

// eq. 18 at j = 0..N-1 on the stencil q(j-1), q(j), q(j+1).
void MakeDynamics(const BipedModel& model, const GaitProblemOptions& o, GaitTranscription* t) {
  const int n = o.num_intervals;
  const DynamicsConstraint dynamics(&model, n,
                                    o.dynamics_by_chain_rule
                                        ? DynamicsConstraint::Evaluation::kChainRule
                                        : DynamicsConstraint::Evaluation::kDirect);
  for (int j = 0; j < n; ++j) {
    ConstraintBlock block =
        MakeBlock(kDynamics, j, dynamics, {QVar(j - 1), QVar(j), QVar(j + 1), UVar(j), TVar()});
    block.affine_parameters = {3};  // ... - u(j)
    t->constraints.push_back(std::move(block));
  }
}

// eq. 21: qd(0) from the ghost node, qd(N) the backward difference
// (PeriodicityConstraint); its position half, q(0) - R q(N), reads only the
// constants.
void MakePeriodicity(const BipedModel& model, const GaitProblemOptions& o,
                     GaitTranscription* t) {
  const int n = o.num_intervals;
  ConstraintBlock block = MakeBlock(
      kPeriodicity, 0, PeriodicityConstraint(&model, n),
      {QVar(-1), QVar(0), QVar(1), QVar(n - 2), QVar(n - 1), QVar(n), TVar()});
  block.leading_constant_values = kNumJoints;
  t->constraints.push_back(std::move(block));
}

// The qd box (eq. 22) at every node: eq. 13 inside, the backward difference
// at N.
void MakeJointRates(const GaitProblemOptions& o, GaitTranscription* t) {
  const int n = o.num_intervals;
  const StateBounds& sb = o.state_bounds;
  const JointRateConstraint central(n, JointRateConstraint::Stencil::kCentral, sb.qd_min,
                                    sb.qd_max);
  const JointRateConstraint backward(n, JointRateConstraint::Stencil::kBackward, sb.qd_min,
                                     sb.qd_max);
  for (int j = 0; j < n; ++j) {
    t->constraints.push_back(
        MakeBlock(kJointRate, j, central, {QVar(j - 1), QVar(j), QVar(j + 1), TVar()}));
  }
  t->constraints.push_back(
      MakeBlock(kJointRate, n, backward, {QVar(n - 2), QVar(n - 1), QVar(n), TVar()}));
}

// Eq. 24 at N/2 and the swing foot above the ground at the other interior
// nodes.
void MakeFootHeights(const BipedModel& model, const GaitProblemOptions& o,
                     GaitTranscription* t) {
  for (int j = 1; j < o.num_intervals; ++j) {
    t->constraints.push_back(MakeBlock(
        kFootHeight, j, SwingFootHeightConstraint(&model, MinimumFootHeight(o, j)), {QVar(j)}));
  }
}

// The experiments' landing (options; none in the literal problem): the swing
// foot above the landing profile on the interpolant of every interval, and
// its touchdown speed at N.
void MakeLanding(const BipedModel& model, const GaitProblemOptions& o, GaitTranscription* t) {
  const int n = o.num_intervals;
  if (o.clearance_on_interpolant) {
    const LandingProfile profile{o.landing_height_m, o.landing_slope_mps};
    for (int j = 0; j < n; ++j) {
      const InterpolatedFootHeightConstraint between(&model, n, j, profile);
      const int a = between.first_node();
      t->constraints.push_back(MakeBlock(kFootHeight, j, between,
                                         {QVar(a), QVar(a + 1), QVar(a + 2), QVar(a + 3), TVar()}));
    }
  }
  if (o.touchdown_speed_mps > 0.0) {
    t->constraints.push_back(
        MakeBlock(kFootHeight, n, TouchdownVelocityConstraint(&model, n, o.touchdown_speed_mps),
                  {QVar(n - 2), QVar(n - 1), QVar(n), TVar()}));
  }
}

// The stance foot's normal force margin (an option) at j = 0..N-1, in the
// foot-height family (the functor's unit, kN, is sized for its weight).
void MakeNormalForces(const BipedModel& model, const GaitProblemOptions& o,
                      GaitTranscription* t) {
  if (o.min_normal_force_n <= 0.0) return;
  const int n = o.num_intervals;
  const NormalForceConstraint force(&model, n, o.min_normal_force_n);
  for (int j = 0; j < n; ++j) {
    t->constraints.push_back(
        MakeBlock(kFootHeight, j, force, {QVar(j - 1), QVar(j), QVar(j + 1), TVar()}));
  }
}

// The torque box (eq. 23) on u(0..N-1) and T_min <= T <= T_max (eq. 19).
void MakeVariableBounds(const GaitProblemOptions& o, GaitTranscription* t) {
  const TorqueBounds& tb = o.torque_bounds;
  for (int j = 0; j < o.num_intervals; ++j) {
    t->bounds.push_back({UVar(j), {tb.u_min.data(), tb.u_min.data() + kNumJoints},
                         {tb.u_max.data(), tb.u_max.data() + kNumJoints}});
  }
  t->bounds.push_back({TVar(), {o.min_duration_s}, {o.max_duration_s}});
}

}  // namespace

std::vector<double> ConstraintBlock::Rows(const double* const* parameters) const {
  std::vector<double> v(num_values()), c(num_rows());
  CHECK(values->Evaluate(parameters, v.data(), nullptr));
  ConstraintRows(kind, num_values(), v.data(), lower.data(), upper.data(), c.data());
  return c;
}

GaitTranscription TranscribeGaitProblem(const BipedModel& model,
                                        const GaitProblemOptions& options) {
  GaitTranscription t;
  MakeJointLimits(options, &t);
  t.constraints_before_costs = static_cast<int>(t.constraints.size());
  MakeCosts(model, options, &t);
  MakeDynamics(model, options, &t);
  MakePeriodicity(model, options, &t);
  MakeJointRates(options, &t);
  MakeFootHeights(model, options, &t);
  MakeLanding(model, options, &t);
  MakeNormalForces(model, options, &t);
  MakeVariableBounds(options, &t);
  return t;
}

double FamilyTolerance(const GaitProblemOptions& o, ConstraintFamily family) {
  switch (family) {
    case kDynamics: return o.dynamics_tolerance_nm;
    case kPeriodicity: return o.periodicity_tolerance;
    case kJointRate:
    case kFootHeight:
    case kJointLimit: return o.inequality_tolerance;
  }
  LOG(FATAL) << "unknown constraint family " << family;
  return 0.0;
}

}  // namespace biped
