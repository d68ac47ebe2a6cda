// Receding horizon control of the paper's §3.2 (eq. 27-32) with h = 1: at
// every control step, with x(0) = x(t) fixed,
//
//   min over q(1), u(0) of
//     phi(x(1)) + eps^0 L(x(0), u(0)) Tc,          phi = dx^T Sf dx (eq. 28-29)
//   s.t. the dynamics (eq. 18, a penalty), Table 2's q and qd boxes at node 1
//        (penalties), |u1| <= 50, |ui| <= 500 (penalties by default; Ceres
//        bounds one option away: RhcOptions::torque_bounds_as_penalty),
//
// L the gait optimizer's Lagrangian (eq. 16) and xo the gait state nearest
// the current one by the hip's position (GaitReference).  The torque applied
// is u(0).  The ceres::Problem is built once; a step only writes the new
// state and reference into RhcConstants, warm-starts from the last solution
// and solves.
#ifndef BIPED_RHC_CONTROLLER_H_
#define BIPED_RHC_CONTROLLER_H_

#include <array>
#include <memory>
#include <string>

#include "biped/bounds.h"
#include "biped/controller.h"
#include "biped/gait.h"
#include "biped/gait_reference.h"
#include "biped/model.h"
#include "ceres/ceres.h"
#include "residuals/rhc_interval_residual.h"

namespace biped {

struct RhcOptions {
  // Tc, the one interval's length; the control period stays the simulator's
  // (10 ms).  §4 has 10 ms; the working setting looks 30 ms ahead.  With
  // h = 1 the endpoint asks for the whole correction within Tc, so the torque
  // it takes grows as 1/Tc^2: at 10 ms the converged RHC keeps the ankle at
  // its 50 N*m bound in 147 of the 394 control steps after E1's push and
  // walks ~4 s of quick short steps before it is back on E0's orbit (not
  // within the 6 s); at 30 ms, 45 steps, and E1 is back on E0's orbit (to
  // 1e-2) by 6 s.  Measured over Tc 20-40 ms x Sf scale 5e3-5e4 (README):
  // E0-E3 walk in every cell from 25 ms with scale >= 1e4.
  double horizon_s = 0.03;
  // The diagonal of Sf: §4's values, 1 on q and 1e-3 on qd ...
  std::array<double, 2 * kNumJoints> endpoint_weights = {1, 1, 1, 1, 1,
                                                         1e-3, 1e-3, 1e-3, 1e-3, 1e-3};
  // ... times endpoint_scale, and each joint's pair (q_i, qd_i) times its
  // torque authority u_max,i / max_j u_max,j if scale_by_torque_authority.
  //
  // The paper's literal Sf (scale 1, no authority scaling) falls within a
  // step: the torque term wu Tc |u|^2 outweighs the endpoint by ~1e4 (Sf_qd
  // Tc^2 against wu Tc M^2), so u(0) is a small fraction of what tracking
  // needs.  The working setting scales Sf until the endpoint dominates
  // (1e4 ~ 10 max M^2) and weights the ankle, which has 50 N*m against the
  // other joints' 500, by 0.1: demanding the nearly passive ankle track as
  // hard as the others makes the solution borrow knee torque to move it.
  double endpoint_scale = 1e4;
  bool scale_by_torque_authority = true;
  // The paper's literal setting: Tc = 10 ms and Sf as printed in §4.
  static RhcOptions PaperLiteral() {
    RhcOptions o;
    o.horizon_s = 0.01;
    o.endpoint_scale = 1.0;
    o.scale_by_torque_authority = false;
    return o;
  }
  // The Lagrangian of eq. 16, as in the gait optimization (Table 2).
  double wu = 1e-4, wv = 1e2, wr = 1e-6;
  double epsilon = 0.36787944117144233;
  double vd_mps = 0.5;
  TorqueBounds torque_bounds = TorqueBounds::Control();
  StateBounds state_bounds;
  // Penalty weights of the dynamics defect (N*m) and of the state boxes.
  // The dynamics defect is an augmented-Lagrangian penalty whose multipliers
  // carry over from step to step (one update per solve).  A pure penalty
  // would need rho ~1e8 to keep eq. 18, and then the dynamics rows outweigh
  // the endpoint and torque rows by ~1e13: the torque is decided by
  // round-off, and the closed loop's outcome changed with the solver's
  // tolerance and warm start (measured).  With rho = 1e4 and the multipliers
  // it does not, and the defect still vanishes while walking.
  double dynamics_rho = 1e4;
  double bounds_rho = 1e4;
  // |u1| <= 50, |ui| <= 500 as an augmented-Lagrangian penalty (the gait's
  // JointLimitResidual on u(0), multipliers carried between steps like the
  // dynamics'), not Ceres parameter bounds.  With h = 1 the problem is a
  // convex piecewise quadratic in (q(1), u(0)), so every converged solve
  // gives the same torque; but with u(0) on a Ceres bound the projected
  // trust-region steps leave the dynamics valley (the dynamics penalty
  // couples q(1) and u(0) with a 1e4-1e8 curvature ratio) and crawl
  // (ceres-solver #187, as in the gait's q box).  Measured after E1's push:
  // 2000 iterations with bounds do not converge, the torque applied was
  // a 20-iteration iterate with a 91 N*m dynamics defect, and the robot fell.
  // With the penalty the same solves converge in <= ~80 iterations.  The
  // applied torque is clamped into the box (a violation of ~1e-6 N*m at
  // most; reported as rhc_max_torque_bound_violation_nm).
  bool torque_bounds_as_penalty = true;
  double torque_rho = 1e4;
  // A solve stops at a relative cost change of 1e-10: a looser stop
  // (Ceres' 1e-6) leaves the torque off the unique minimizer by enough to
  // change E1's outcome, and 1e-10 to 1e-14 agree on it (measured).
  // Non-monotonic steps let Gauss-Newton change the active set of the
  // one-sided penalties without the trust region collapsing: the same
  // minimizer in 69 instead of ~250 iterations after E1's push.
  int max_iterations = 100;
  double function_tolerance = 1e-10;
  bool use_nonmonotonic_steps = true;

  std::string Validate() const;
};

class RhcController : public Controller {
 public:
  RhcController(const BipedModel& model, const Gait& gait, const RhcOptions& options);
  ~RhcController() override;

  std::string name() const override { return "rhc"; }
  Vec5<double> Compute(const ControllerInput& in) override;
  void WriteSummaryFields(JsonWriter* json) const override;

  // Diagnostics of the last solve.
  const ceres::Solver::Summary& last_summary() const { return summary_; }
  Vec5<double> last_q1() const { return Vec5<double>(q1_.data()); }
  // ||M qdd + h - u||_inf at the last solution, N*m.
  double last_dynamics_defect() const { return last_defect_; }
  double max_dynamics_defect() const { return max_defect_; }
  // Solves that stopped at max_iterations, and the largest amount by which a
  // solution left the torque box before the clamp (N*m).
  int iteration_limit_hits() const { return iteration_limit_hits_; }
  double max_torque_bound_violation() const { return max_torque_violation_; }
  const RhcConstants& constants() const { return constants_; }
  const GaitReference& reference() const { return reference_; }

 private:
  const BipedModel& model_;
  RhcOptions options_;
  GaitReference reference_;
  RhcConstants constants_;
  std::array<double, 2 * kNumJoints> sf_;
  std::unique_ptr<DynamicsResidual::PenaltyType> dynamics_penalty_;
  std::unique_ptr<JointRateBoundResidual::PenaltyType> rate_penalty_;
  std::unique_ptr<JointLimitResidual::PenaltyType> limit_penalty_;
  std::unique_ptr<JointLimitResidual::PenaltyType> torque_penalty_;  // or null
  const DynamicsResidual* dynamics_ = nullptr;  // owned by the problem
  std::array<double, kNumJoints> q1_;
  std::array<double, kNumJoints> u0_;
  std::array<double, kNumJoints> last_qdd_;  // of the last solution (warm start)
  std::unique_ptr<ceres::Problem> problem_;
  ceres::Solver::Options solver_options_;
  ceres::Solver::Summary summary_;
  double last_defect_ = 0.0;
  double max_defect_ = 0.0;
  int solves_ = 0;
  int max_iterations_used_ = 0;
  int failed_solves_ = 0;
  int iteration_limit_hits_ = 0;
  double max_torque_violation_ = 0.0;
};

}  // namespace biped

#endif  // BIPED_RHC_CONTROLLER_H_
