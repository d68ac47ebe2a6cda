// Receding horizon control of the paper's §3.2 (eq. 27-32) with h = 1: at
// every control step, with x(0) = x(t) fixed,
//
//   min over q(1), u(0) of
//     phi(x(1)) + eps^0 L(x(0), u(0)) Tc,          phi = dx^T Sf dx (eq. 28-29)
//
//   or, with the cost-to-go endpoint, phi = eps^Tc V(x(1)), V the gait's own
//   cost-to-go of J1 expanded at the gait state nearest xo(t' + Tc)
//   (include/biped/cost_to_go.h): the Bellman step of the discounted J1,
//   s.t. the dynamics (eq. 18), Table 2's q and qd boxes at node 1, and
//        |u1| <= 50, |ui| <= 500: augmented-Lagrangian penalties,
//
// L the gait optimizer's Lagrangian (eq. 16) and xo the gait state nearest
// the current one by the hip's position (GaitReference).  The torque applied
// is u(0), clamped into the box.  The ceres::Problem is built once; a step
// only writes the new state and reference, warm-starts from the last
// solution and solves.  (README, "Receding horizon control", has the
// decisions behind each piece and their evidence.)
#ifndef BIPED_RHC_CONTROLLER_H_
#define BIPED_RHC_CONTROLLER_H_

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "biped/bounds.h"
#include "biped/controller.h"
#include "biped/cost_to_go.h"
#include "biped/gait.h"
#include "biped/gait_reference.h"
#include "biped/model.h"
#include "biped/option_error.h"
#include "ceres/solver.h"

namespace biped {

struct RhcOptions {
  // Tc (s), the one interval's length; the control period is the simulator's.
  // §4 has 10 ms; the working setting looks 30 ms ahead.
  double horizon_s = 0.03;
  // The diagonal of Sf before scaling: §4's 1 on q and 1e-3 on qd ...
  std::array<double, 2 * kNumJoints> endpoint_weights = {1, 1, 1, 1, 1,
                                                         1e-3, 1e-3, 1e-3, 1e-3, 1e-3};
  // ... times endpoint_scale, and each joint's pair (q_i, qd_i) times its
  // torque authority u_max,i / max_j u_max,j if scale_by_torque_authority.
  double endpoint_scale = 1e4;
  bool scale_by_torque_authority = true;
  // The paper's literal setting: Tc = 10 ms and Sf as printed in §4.
  static RhcOptions PaperLiteral();
  // The endpoint: eq. 28's diagonal Sf above, or the gait's cost-to-go of J1
  // (CostToGo, computed at construction from the gait and the Lagrangian's
  // weights below; Sf unused).
  enum class Endpoint { kDiagonal, kCostToGo };
  Endpoint endpoint = Endpoint::kDiagonal;
  // The cost-to-go setting: Tc = 10 ms (§4's) and the cost-to-go endpoint,
  // its linear term making the gait the one-step problem's fixed point
  // (CostToGoExpansion::gait_fixed_point).
  static RhcOptions CostToGoSetting();
  // What the cost-to-go's expansion holds (cost_to_go.h; undiscounted, eps^Tc
  // is off the endpoint too).
  CostToGoExpansion cost_to_go;
  // The expansion's linear term g (true: V as computed; false: g = 0, the
  // gait the minimizer of V at every phase).
  bool cost_to_go_linear_term = true;

  // The Lagrangian of eq. 16, as in the gait optimization (Table 2).
  double wu = 1e-4, wv = 1e2, wr = 1e-6;
  double epsilon = 0.36787944117144233;
  double vd_mps = 0.5;
  TorqueBounds torque_bounds = TorqueBounds::Control();
  StateBounds state_bounds;
  // Penalty weights of the dynamics defect (N*m), of the q and qd boxes at
  // node 1 and of the torque box; their multipliers carry over from step to
  // step, one update per solve.
  double dynamics_rho = 1e4;
  double bounds_rho = 1e4;
  double torque_rho = 1e4;
  // A solve stops at max_iterations (counted as a hit) or at a relative cost
  // change of function_tolerance.
  int max_iterations = 100;
  double function_tolerance = 1e-10;

  // The first invalid field, or nothing.
  std::optional<OptionError> Validate() const;
};

class RhcController : public Controller {
 public:
  // The options must be valid (Validate(); CHECK).  With the cost-to-go
  // endpoint the expansion may not exist for the gait and options (e.g. a
  // torque Hessian that is not positive definite): then ok() is false,
  // construction_error() says why, and the controller must not be used.
  RhcController(const BipedModel& model, const Gait& gait, const RhcOptions& options);
  bool ok() const { return construction_error_.empty(); }
  const std::string& construction_error() const { return construction_error_; }
  ~RhcController() override;

  std::string name() const override { return "rhc"; }
  Vec5<double> Compute(const ControllerInput& in) override;
  void WriteSummaryFields(JsonWriter* json) const override;
  // The nearest-state reference becomes `gait`'s and the Lagrangian's speed
  // target vd_mps (RhcOptions::vd_mps); the warm start and the penalties'
  // multipliers carry over.  False (nothing changed, the reason logged) if
  // the cost-to-go endpoint cannot be computed for `gait`.
  bool SetReference(const Gait& gait, double vd_mps) override;

  // Diagnostics of the last solve.
  const ceres::Solver::Summary& last_summary() const;
  Vec5<double> last_q1() const;
  // xo(t' + Tc) = (q, qd), the endpoint's reference.
  Eigen::Matrix<double, 2 * kNumJoints, 1> last_reference() const;
  // ||M qdd + h - u||_inf at the last solution, and the largest so far, N*m.
  double last_dynamics_defect() const { return last_defect_; }
  double max_dynamics_defect() const { return max_defect_; }
  // Solves that stopped at max_iterations, and the largest amount by which a
  // solution left the torque box before the clamp (N*m).
  int iteration_limit_hits() const { return iteration_limit_hits_; }
  double max_torque_bound_violation() const { return max_torque_violation_; }
  // The cost-to-go of the endpoint (null for the diagonal one) and the
  // seconds its computation took.
  const CostToGo* cost_to_go() const { return cost_to_go_.get(); }
  double cost_to_go_seconds() const { return cost_to_go_seconds_; }

 private:
  struct Problem;  // the residual blocks, their penalties and constants
  void AddIntervalBlock();  // eq. 30's interval, with options_.vd_mps
  // cost_to_go_ from options_; false (cost_to_go_ unchanged) with the reason.
  bool ComputeCostToGo(const Gait& gait, std::string* why);

  const BipedModel& model_;
  RhcOptions options_;
  GaitReference reference_;
  std::array<double, 2 * kNumJoints> sf_;
  std::unique_ptr<Problem> problem_;
  std::unique_ptr<CostToGo> cost_to_go_;
  double cost_to_go_seconds_ = 0.0;
  std::string construction_error_;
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
