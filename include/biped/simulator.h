// Hybrid closed-loop simulator of the paper's eq. 5-6: single support
//
//   qdd = M(q)^-1 (u - h(q, qd) + J_hip(q)^T F(t))                    (eq. 5)
//
// integrated by classical RK4 at a fixed step (at most integration_step_s,
// every interval between two breakpoints cut into equal steps), until the
// swing foot reaches the ground, x in S = {p2v = 0, p2v_dot < 0}; then the
// rigid impact map and the relabelling x+ = Delta(x-) (eq. 6, 4), the legs
// swap roles and single support resumes.
//
// Breakpoints, where the integration is split exactly: the control grid
// t_k = k * control_period_s (k times the period, never accumulated), the two
// ends of the push [impulse_time_s, impulse_time_s + impulse_duration_s), and
// the end of the run.  The controller is called on the grid and once more
// just after each impact; its torque is held until the next call, except for
// a continuous controller (Controller::continuous()), whose law is evaluated
// at every RK4 stage: the closed loop is then the ODE qdd = f(x, u(t, x)),
// integrated to RK4's order, and sum_sq_torque integrates u^T u by the same
// stages.  The push
// is F = (impulse_ns / impulse_duration_s, 0) N at the hip (docs/conventions.md:
// 100 * I N over 0.01 s).
//
// The impact is located inside the RK4 step where p2v changes sign: the step
// is re-integrated from its start to candidate lengths tau, and
// g(tau) = p2v(RK4(x0, tau)) is solved by safeguarded regula falsi (Illinois)
// to a bracket shorter than event_time_tolerance_s.
//
// The impact event is armed only once the swing foot has been higher than
// arming_height_m during the current step (in every step, from the start and
// after every impact): at rest both feet touch the ground, and just after an
// impact the new swing foot is on it.  Until then a swing foot more than
// scuff_depth_m below the ground is a fall ("scuffing").
//
// The simulated robot may differ from the controller's model: its torso mass
// and inertia are scaled by torso_mass_scale (§4.2); controllers keep Table 1.
//
// Falls stop the run at the state that failed (see FallReason).  Contact
// forces are those of the pinned-foot model (GroundReaction); the paper pins
// the stance foot and checks nothing, we check that the foot stays on the
// ground and does not slip.
#ifndef BIPED_SIMULATOR_H_
#define BIPED_SIMULATOR_H_

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "biped/controller.h"
#include "biped/model.h"
#include "biped/option_error.h"

namespace biped {

// Why a run stopped early.  Names (FallReasonName) are the summary's
// "fall_reason" strings.
enum class FallReason {
  kNone,
  kNan,                 // a non-finite state or torque: never integrated on
  kHipTooLow,           // hip below min_hip_height_m
  kKneeTouchedGround,   // either knee at or below the ground
  kTorsoTouchedGround,  // the torso's top at or below the ground
  kStanceFootLiftOff,   // f1v <= 0: the ground would have to pull the foot
  kSlip,                // |f1h| > mu f1v
  kImpactSlip,          // the impact impulse outside the friction cone
  kImpactPullsGround,   // vertical impact impulse <= 0
  kJointOutOfBounds,    // q beyond Table 2's box by joint_limit_margin_rad
  kScuffing,            // unarmed swing foot deeper than scuff_depth_m
};
const char* FallReasonName(FallReason reason);

// How the stance foot holds on to the ground.
enum class ContactModel {
  // It rests on the ground and holds by Coulomb friction: f1v <= 0
  // ("stance_foot_lift_off"), |f1h| > mu f1v ("slip"), and an impact impulse
  // that pulls the new stance foot down or lies outside the friction cone
  // ("impact_pulls_ground", "impact_slip") are falls.
  kUnilateral,
  // The paper's idealization: its model pins the stance foot (§2), so any
  // force holds it.  The forces are recorded (min_f1v, pull_time_s, the
  // friction ratios) but end nothing.
  kPinned,
};
const char* ContactModelName(ContactModel contact);

// When the simulated robot has fallen (or left what the model describes).
struct FallCriteria {
  // A crouch far below anything walking needs: the gait's hip is ~0.74 m
  // high, and the stance knee within Table 2 (q2 >= -0.8) keeps it above
  // ~0.68 m when the stance leg is upright.
  double min_hip_height_m = 0.5;
  // Table 2's box is the optimizer's; a pushed robot may leave it a little.
  // 0.35 rad (20 degrees) beyond it is past any joint stop: e.g. a knee
  // bent backwards by 20 degrees (q2 > 0.35 or q5 < -0.35).  Only angles are
  // checked: the push itself drives the rates past Table 2's 5 rad/s.
  double joint_limit_margin_rad = 0.35;
  ContactModel contact = ContactModel::kUnilateral;
  // Coulomb friction at the stance foot, for the stance force and the impact
  // impulse (kUnilateral only).  +infinity disables both slip checks.
  double friction_mu = 1.0;
  // The arming rule (docs/conventions.md).
  double arming_height_m = 0.01;
  double scuff_depth_m = 1e-3;
};

struct SimulationOptions {
  double duration_s = 6.0;
  double control_period_s = 0.01;
  // RK4 step bound.  Halving it from 1 ms changes the state after 1 s of PD
  // walking by ~1e-9 (simulator_test), far below anything that matters.
  double integration_step_s = 1e-3;
  double impulse_ns = 0.0;  // N*s; the sign is the force's direction
  double impulse_time_s = 2.21;
  double impulse_duration_s = 0.01;
  double torso_mass_scale = 1.0;  // of the simulated robot only
  double event_time_tolerance_s = 1e-12;
  FallCriteria fall;
};

// The largest integration step ValidateOptions accepts.
constexpr double kMaxIntegrationStep_s = 1e-3;

std::optional<OptionError> ValidateOptions(const SimulationOptions& options);

struct RobotState {
  Vec5<double> q = Vec5<double>::Zero();
  Vec5<double> qd = Vec5<double>::Zero();
};

// Where the run starts: the state in the stance labels, the stance leg, and
// the stance ankle's world x.
struct InitialState {
  RobotState state;
  bool left_leg_in_stance = true;
  double stance_foot_x_m = 0.0;
};

// One row per controller call (plus the final state), docs/conventions.md.  The
// state is the state at t; u and fx_ext are held from t to the next row (a
// continuous controller's u is its torque at t; it changes in between).
struct TimeSeriesRow {
  double t = 0.0;
  bool left_leg_in_stance = true;
  int steps = 0;
  Vec5<double> q, qd, u;
  double hip_x = 0.0;      // world
  double hip_x_rel = 0.0;  // from the stance ankle (Fig. 5a)
  double hip_y = 0.0;
  double hip_vx = 0.0;
  // The whole robot's centre of mass (the simulated robot's masses): world,
  // from the stance ankle, height, and velocity.
  double com_x = 0.0, com_x_rel = 0.0, com_y = 0.0;
  double com_vx = 0.0, com_vy = 0.0;
  double stance_foot_x = 0.0;  // world
  double swing_foot_y = 0.0;
  double f1h = 0.0, f1v = 0.0;  // ground reaction at t (u and the force at t)
  double xcop = 0.0;            // -u1 / f1v (§4)
  // Mean horizontal hip force over [t, next row's t) (the impulse delivered
  // there divided by the interval), so that sum fx_ext * dt is the impulse
  // even when the push does not start on a row; the force at t on the last
  // row.
  double fx_ext = 0.0;
  double pitch = 0.0, pitch_rate = 0.0;  // eq. 33, left thigh
};

struct ImpactRecord {
  double t = 0.0;
  RobotState minus;  // before, old labels
  RobotState plus;   // after, relabelled
  double swing_foot_height_m = 0.0;   // p2v at the located event (~0)
  double swing_foot_vy_mps = 0.0;     // p2v_dot before the impact (< 0)
  Vec2<double> impulse;               // on the new stance foot, N*s
  Vec2<double> old_stance_foot_velocity;  // just after (y > 0: lifts off)
  double step_length_m = 0.0;         // new stance x - old stance x
  double poincare_error = std::numeric_limits<double>::quiet_NaN();
};

struct SimulationResult {
  std::vector<TimeSeriesRow> rows;
  std::vector<ImpactRecord> impacts;
  bool fell = false;
  FallReason fall_reason = FallReason::kNone;
  double fall_time_s = std::numeric_limits<double>::quiet_NaN();
  std::string fall_detail;  // the offending quantity, for people
  int steps = 0;
  double duration_s = 0.0;      // simulated, up to the fall if any
  double sum_sq_torque = 0.0;   // integral of u^T u dt (exact: u is held)
  double mean_speed_last_2s = std::numeric_limits<double>::quiet_NaN();
  // Over every checked state (each RK4 step's end and each interval's
  // start): xcop and the friction ratios where f1v > 0 and the state is not
  // a fall (so a slip's ratio is in fall_detail: run with mu = inf to see
  // the whole demand); min_f1v also at the state that fell.
  double max_abs_xcop = 0.0;
  double min_f1v = std::numeric_limits<double>::infinity();
  double min_f1v_push = std::numeric_limits<double>::infinity();  // while pushed
  double max_friction_ratio = 0.0;          // |f1h| / f1v, whole run
  double max_friction_ratio_push = 0.0;     // while the push acts
  double max_friction_ratio_no_push = 0.0;  // while it does not
  double max_impact_friction_ratio = 0.0;   // |impulse x| / impulse y
  // kPinned only: when the ground first had to pull the stance foot down
  // (f1v <= 0, or a downward impact impulse), and for how long in all
  // (integration steps that ended with f1v <= 0).
  double first_pull_time_s = std::numeric_limits<double>::quiet_NaN();
  double pull_time_s = 0.0;
  std::vector<double> solve_us;             // wall time of each Compute()
  int integration_steps = 0;
};

// Runs the closed loop from `start`.  If `poincare_reference` is given (the
// gait's post-impact state), every impact gets its distance to it.
SimulationResult Simulate(const SimulationOptions& options, const InitialState& start,
                          const std::optional<RobotState>& poincare_reference,
                          Controller* controller);

// {median, p99, max} of the samples (nearest rank); NaN if empty.
struct SampleSummary {
  double median, p99, max;
};
SampleSummary Summarize(std::vector<double> samples);

namespace internal {
// The simulator's right-hand side: BipedModel::ForwardDynamics' formula
// qdd = M^-1 (u - h + J_hip^T f_hip), with J_hip evaluated only while a
// force acts and M solved by an LDL^T factorization written out for 5x5.
// Together about twice as fast as ForwardDynamics (which spends half its time
// in the hip Jacobian's sines and in Eigen's general LLT), which the goal of
// 1000x real time needs.  Exposed so that a test can hold it to
// ForwardDynamics.
Vec5<double> SimulatorForwardDynamics(const BipedModel& model, const Vec5<double>& q,
                                      const Vec5<double>& qd, const Vec5<double>& u,
                                      const Vec2<double>& f_hip);
// Solves m x = b for a symmetric positive definite m (NaN if it is not).
Vec5<double> SolveSymmetricPositiveDefinite(const Mat5<double>& m, const Vec5<double>& b);
}  // namespace internal

}  // namespace biped

#endif  // BIPED_SIMULATOR_H_
