// The cost-to-go of J1 along a gait, for the receding horizon controller's
// endpoint (the paper's conclusion: "If the endpoint cost function of RHC
// returns the future cost, then RHC becomes trajectory optimization with an
// infinite horizon").
//
// J1 is autonomous (eq. 16's L does not depend on time; the discount is a
// factor per second), so its optimal cost-to-go V(x) is a function of the
// state alone.  Near the gait it is expanded at the gait's states xo(s_k),
//
//   V(xo(s_k) + dx) ~ V(s_k) + g_k^T dx + 1/2 dx^T P_k dx,
//
// on a grid of phases s_0 = 0 < s_1 = r < ... < s_K = T with steps of the
// controller's Tc but the first (r = T - (K-1) Tc in (0, Tc]), so that the
// last step ends at the impact.  The model is the RHC's own one-step model
// (RhcStepModel: the stencil of eq. 30 with the dynamics solved, a
// constant-acceleration step), its running cost the RHC's (RhcStageCost,
// 1/2 ||r||^2 = L h, Gauss-Newton Hessian J^T J).  The gait is not a
// trajectory of that model (its nodes are dt = T/N apart, its states cubic
// Hermite between them), so every step has a nominal torque uo_k, the least
// squares fit of the step's two equations in acceleration units,
//
//   qdd_k = ( 2 (q_k+1 - q_k - h qd_k) / h^2 + (qd_k+1 - qd_k) / h ) / 2,
//   uo_k  = M(q_k) qdd_k + h(q_k, qd_k),
//
// and the defect d_k = f(xo_k, uo_k) - xo_k+1 enters the recursion (affine
// LQ).  Per step, with gamma_k = eps^h_k (1 undiscounted), the torques free
// (the torque box is not in the expansion):
//
//   Q(dx, du) = l_k(dx, du) + gamma_k V_k+1(A dx + B du + d)
//   du* = -K_k dx - k_k,   P_k = Qxx - Qux^T K_k,   g_k = Qx - Qux^T k_k.
//
// Through the impact, pre-impact (old labels) to post-impact (new labels),
//
//   V_K(dx) = V_0(S dx + e),  S = DDelta + (f+ - DDelta f-) grad_y^T / (grad_y^T f-),
//
// S the saltation matrix of the event y_swing foot(q) = 0 (DDelta the
// Jacobian of the impact map with the relabelling, f-+ the state's rates
// just before and after with the gait's first and last torques) and
// e = Delta(xo(T)) - xo(0) the gait's periodicity defect.  The recursion
// runs backward stride after stride from V = 0 until P_0 and g_0 repeat to
// `tolerance` (relative, max norm).
//
// The gait is optimal under constraints, not for J1 alone (which would choose
// another step), and the expansion can keep the ones the gait holds with
// equality: eq. 20 (the stride ends at q(T) = qf), Table 2's u1 = 0, and the
// q box where the gait is on it.  A step that must end with rows C of q at
// the gait's, C (A dx + B du + d) = 0, takes du = -K dx - k from the null
// space of G = C B (B's q rows are h^2/2 M^-1: G has full row rank for up to
// as many rows as free torques), and V_k is that affine policy's
// l(dx, du) + gamma V_k+1(A dx + B du + d), exactly.  The last node keeps V_0(S dx + e)
// unconstrained (the endpoint past the gait's end: the constraint is then
// behind the robot).  Each P_k is symmetrized; its
// eigenvalues below `eigenvalue_floor` times its largest are raised to that
// floor (counted and reported) before the square root R_k (P = R^T R) and
// c_k = R_k^-T g_k the endpoint residual uses.
//
// With `second_order` the recursion is DDP's instead of Gauss-Newton's: the
// step's Hessian gets the co-state's curvature of the dynamics,
//
//   H_k += sum_i w_i grad^2 f_i(xo_k, uo_k),   w = gamma_k (P_k+1 d_k + g_k+1),
//
// w the gradient of gamma V_k+1 at the step's nominal end (the Hessians of the
// ten outputs of RhcStepModel in (x, u) by central differences of its
// autodiff Jacobian, StepModelHessians).  The step is linear in u, so the
// curvature enters Qxx and Qux only; where it leaves P_k indefinite, P_k's
// negative eigenvalues are raised to zero (counted, and the largest reported
// relative to P_k's largest), which keeps the torque Hessian
// Quu = H_uu + B^T gamma P_k+1 B positive definite.
//
// With `gait_fixed_point` (the RHC's cost-to-go setting) the recursion is
// as above, and then each node's g is corrected so that the gait is the
// one-step problem's solution on it (CostToGoExpansion::gait_fixed_point):
// the constraints the gait is optimal under would supply that share of the
// gradient in the gait's problem, and without it the policy's feed-forward
// k_k drives the robot off the gait.
#ifndef BIPED_COST_TO_GO_H_
#define BIPED_COST_TO_GO_H_

#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "biped/bounds.h"
#include "biped/gait.h"
#include "biped/model.h"
#include "biped/option_error.h"

namespace biped {

using Vec10 = Eigen::Matrix<double, 10, 1>;
using Mat10 = Eigen::Matrix<double, 10, 10>;
using Mat10x5 = Eigen::Matrix<double, 10, 5>;
using Mat5x10 = Eigen::Matrix<double, 5, 10>;

// What the expansion holds and keeps (the RHC's options carry the same
// struct: RhcOptions::cost_to_go).
struct CostToGoExpansion {
  bool discounted = true;  // false: gamma = 1 (a diagnostic)
  // eq. 20 of the gait's problem: the stride ends at the posture qf = q(N).
  // True: the expansion is the cost-to-go of J1 under that constraint (the
  // problem the gait is optimal for); false: of J1 alone.
  bool final_posture_fixed = true;
  // Table 2's gait has u1 = 0 (no ankle torque): true keeps the ankle's torque
  // at the gait's in the expansion (the gait's problem), false frees it (the
  // RHC's |u1| <= 50 box, not in the expansion).
  bool ankle_torque_fixed = true;
  // The joints the gait holds at a bound of Table 2's q box (eq. 22: the
  // stance knee straight at q2 = 0 for the stride's second half) are held
  // there in the expansion too, at every step whose next node has them
  // within CostToGoOptions::active_tolerance_rad of the bound (false: free).
  bool active_boxes_held = true;
  // The running cost's first-order terms in the recursion: true, J1's; false,
  // dropped (the gait a stationary point of its problem's Lagrangian, whose
  // gradient vanishes at the optimum: the multipliers of the constraints the
  // gait file does not carry balance J1's gradient); the defects d stay.
  bool stage_gradient = true;
  // DDP's second-order terms of the dynamics in the recursion (see above);
  // false: Gauss-Newton.
  bool second_order = false;
  // The endpoint's linear term corrected so that the gait is the one-step
  // problem's solution on the gait: after the recursion, every node k+1's g
  // gets the least change in the range of the step's B_k that makes
  // grad_u + gamma B_k^T (P_k+1 d_k + g_k+1) = 0 (the step's torque gradient
  // at the nominal torques; only B_k^T g_k+1 enters that step's choice of
  // torques).  The constraints' multipliers would do it in the gait's
  // problem; false: J1's own gradient.
  bool gait_fixed_point = false;
};

struct CostToGoOptions : CostToGoExpansion {
  double step_s = 0.01;  // the controller's Tc
  // eq. 16's weights and discount (Table 2), vd the speed target.
  double wu = 1e-4, wv = 1e2, wr = 1e-6;
  double epsilon = 0.36787944117144233;
  double vd_mps = 0.5;
  Vec5<double> q_min = StateBounds().q_min;
  Vec5<double> q_max = StateBounds().q_max;
  double active_tolerance_rad = 1e-6;
  double tolerance = 1e-10;
  int max_strides = 1000;
  double eigenvalue_floor = 1e-12;

  std::optional<OptionError> Validate() const;
};

// One grid phase: the expansion and the step from it to the next phase.
struct CostToGoNode {
  double s = 0.0;  // phase, s
  Vec10 x = Vec10::Zero();  // xo(s)
  Mat10 P = Mat10::Zero();
  Vec10 g = Vec10::Zero();
  // P = R^T R (after the floor) and c = R^-T g.
  Mat10 R = Mat10::Zero();
  Vec10 c = Vec10::Zero();
  // The step to the next phase (none at the last node, s = T).
  double h = 0.0;
  double gamma = 1.0;
  Vec5<double> u_nominal = Vec5<double>::Zero();
  Mat10 A = Mat10::Zero();
  Mat10x5 B = Mat10x5::Zero();
  Vec10 d = Vec10::Zero();
  // Running cost 1/2 [dx; du]^T H [dx; du] + q^T [dx; du] (+ const).
  Eigen::Matrix<double, 15, 15> H = Eigen::Matrix<double, 15, 15>::Zero();
  Eigen::Matrix<double, 15, 1> grad = Eigen::Matrix<double, 15, 1>::Zero();
  // With second_order: the dynamics' curvature sum_i w_i grad^2 f_i of the
  // last stride (zero otherwise); the recursion's Hessian is H + curvature.
  Eigen::Matrix<double, 15, 15> curvature = Eigen::Matrix<double, 15, 15>::Zero();
  // The LQ policy du = -K dx - k.
  Mat5x10 K = Mat5x10::Zero();
  Vec5<double> k = Vec5<double>::Zero();
};

class CostToGo {
 public:
  // False, with *why, if the recursion does not become periodic within
  // max_strides or a step is not solvable.
  static bool Compute(const BipedModel& model, const Gait& gait, const CostToGoOptions& options,
                      CostToGo* out, std::string* why);

  const std::vector<CostToGoNode>& nodes() const { return nodes_; }
  // The node whose phase is nearest s; s >= T gives the last (pre-impact).
  int NearestNode(double s) const;
  // Saltation matrix and periodicity defect of the impact (see above).
  const Mat10& saltation() const { return saltation_; }
  const Vec10& impact_defect() const { return impact_defect_; }
  int strides() const { return strides_; }
  // Rows held at an active box, summed over the steps but the last.
  int held_rows() const { return held_rows_; }
  double last_change() const { return last_change_; }
  // Eigenvalues raised to the floor, over all nodes, and the smallest ratio
  // lambda_min / lambda_max of any P_k before the floor.
  int floored_eigenvalues() const { return floored_; }
  double min_eigenvalue_ratio() const { return min_ratio_; }
  // The linear closed loop's monodromy over one stride (S prod (A - B K)) and
  // its eigenvalues: the LQ's own Floquet multipliers.
  const Mat10& monodromy() const { return monodromy_; }
  std::vector<std::complex<double>> Multipliers() const;
  // With second_order: the nodes of the last stride whose P had negative
  // eigenvalues raised to zero, and the largest such eigenvalue's magnitude
  // relative to that P's largest (over all strides).
  int regularized_steps() const { return regularized_steps_; }
  double max_regularization() const { return max_regularization_; }

  // The affine policy u = uo_k - K_k (x - xo_k) - k_k on the nonlinear
  // one-step model (RhcStepModel) from x0 at phase 0, `strides` strides of the
  // grid with the nonlinear impact map (RhcImpactMap) at each grid end (at
  // the grid's time, not at the foot's touchdown): the largest |q - qo|
  // (max norm, rad) of each stride, into *max_deviation.
  void RollOut(const BipedModel& model, const Vec10& x0, int strides,
               std::vector<double>* max_deviation) const;

 private:
  std::vector<CostToGoNode> nodes_;
  Mat10 saltation_ = Mat10::Zero();
  Vec10 impact_defect_ = Vec10::Zero();
  Mat10 monodromy_ = Mat10::Zero();
  int strides_ = 0;
  int held_rows_ = 0;
  double last_change_ = 0.0;
  int floored_ = 0;
  double min_ratio_ = 0.0;
  int regularized_steps_ = 0;
  double max_regularization_ = 0.0;
};

// The Hessians in z = (x, u) of the ten outputs of RhcStepModel at (x, u),
// by central differences (relative step `step`) of its autodiff Jacobian,
// symmetrized: (*hessians)[i] = grad^2 f_i.
void StepModelHessians(const BipedModel& model, double h, const Vec10& x, const Vec5<double>& u,
                       std::vector<Eigen::Matrix<double, 15, 15>>* hessians,
                       double step = 1e-5);

}  // namespace biped

#endif  // BIPED_COST_TO_GO_H_
