#include "biped/simulator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <sstream>
#include <utility>

#include "biped/bounds.h"
#include "biped/io.h"
#include "glog/logging.h"

namespace biped {
namespace {

// Breakpoints (the push's ends, the end of the run) this close to a control
// grid time are moved onto it, so that floating-point noise (2.21 vs
// 221 * 0.01 = 2.2100000000000004) does not create intervals of 1e-16 s.  It
// changes a 4000 N push by at most 4000 N * 1e-12 s.
constexpr double kGridSnap_s = 1e-12;
// The window of mean_speed_last_2s.
constexpr double kMeanSpeedWindow_s = 2.0;
// Illinois iterations are capped; each halves the bracket at worst every
// other iteration, so this is far more than a 1 ms step needs to reach 1e-12 s.
constexpr int kMaxEventIterations = 200;
// An interval of 0.01 s is 10 steps of 1 ms even when 0.01 / 0.001 rounds to
// 10.000000000000002.
constexpr double kStepCountSlack = 1e-9;

bool AllFinite(const Vec5<double>& v) { return v.allFinite(); }

std::string Describe(const char* what, double value, const char* unit) {
  std::ostringstream s;
  s << what << " = " << value << " " << unit;
  return s.str();
}

// One closed-loop run: the simulated robot, its mutable state and what is
// recorded about it.
class Run {
 public:
  Run(const SimulationOptions& options, const std::optional<RobotState>& poincare_reference,
      Controller* controller)
      : options_(options),
        model_(ModelParameters().WithTorsoMassScale(options.torso_mass_scale)),
        poincare_reference_(poincare_reference),
        controller_(controller),
        continuous_(controller->continuous()),
        push_force_n_(options.impulse_ns / options.impulse_duration_s) {
    push_start_s_ = SnapToGrid(options.impulse_time_s);
    push_end_s_ = SnapToGrid(options.impulse_time_s + options.impulse_duration_s);
    end_s_ = SnapToGrid(options.duration_s);
  }

  SimulationResult Execute(const InitialState& start);

 private:
  // --- time ------------------------------------------------------------------
  double GridTime(long k) const { return static_cast<double>(k) * options_.control_period_s; }
  double SnapToGrid(double t) const {
    const double grid = GridTime(std::lround(t / options_.control_period_s));
    return std::abs(grid - t) <= kGridSnap_s ? grid : t;
  }
  bool PushActive(double t) const {
    return options_.impulse_ns != 0.0 && t >= push_start_s_ && t < push_end_s_;
  }
  // The hip force on [t, next breakpoint): constant there by construction.
  Vec2<double> HipForce(double t) const {
    return Vec2<double>(PushActive(t) ? push_force_n_ : 0.0, 0.0);
  }
  double NextBreakpoint(double t) const {
    double next = std::min(GridTime(grid_k_ + 1), end_s_);
    for (const double edge : {push_start_s_, push_end_s_}) {
      if (options_.impulse_ns != 0.0 && edge > t) next = std::min(next, edge);
    }
    return next;
  }

  // --- dynamics ---------------------------------------------------------------
  // The controller's input at (t, x), in the current labels.
  ControllerInput InputAt(double t, const RobotState& x) const {
    ControllerInput in;
    in.t = t;
    in.time_since_impact_s = t - last_impact_s_;
    in.q = x.q;
    in.qd = x.qd;
    in.left_leg_in_stance = left_leg_in_stance_;
    in.steps = result_.steps;
    return in;
  }
  // The torque at (t, x) inside an interval: the held u_, or a continuous
  // controller's law there.
  Vec5<double> TorqueAt(double t, const RobotState& x) const {
    return continuous_ ? controller_->Compute(InputAt(t, x)) : u_;
  }
  Vec5<double> Acceleration(const RobotState& x, const Vec5<double>& u) const {
    return internal::SimulatorForwardDynamics(model_, x.q, x.qd, u, force_);
  }
  // qdd at x under the current torque u_.
  Vec5<double> Acceleration(const RobotState& x) const { return Acceleration(x, u_); }
  // One classical RK4 step of length h from (t0, x0), whose acceleration a0
  // under u_ is known (eq. 5 with F held, and u held or, for a continuous
  // controller, evaluated at each stage with u_ its value at x0).  If
  // sq_torque_integral is given it gets the integral of u^T u over the step
  // by the same stages (the RK4 of the augmented state; exact for a held u).
  RobotState Rk4Step(double t0, const RobotState& x0, const Vec5<double>& a0, double h,
                     double* sq_torque_integral = nullptr) const {
    const RobotState x2{x0.q + 0.5 * h * x0.qd, x0.qd + 0.5 * h * a0};
    const Vec5<double> u2 = TorqueAt(t0 + 0.5 * h, x2);
    const Vec5<double> a2 = Acceleration(x2, u2);
    const RobotState x3{x0.q + 0.5 * h * x2.qd, x0.qd + 0.5 * h * a2};
    const Vec5<double> u3 = TorqueAt(t0 + 0.5 * h, x3);
    const Vec5<double> a3 = Acceleration(x3, u3);
    const RobotState x4{x0.q + h * x3.qd, x0.qd + h * a3};
    const Vec5<double> u4 = TorqueAt(t0 + h, x4);
    const Vec5<double> a4 = Acceleration(x4, u4);
    if (sq_torque_integral != nullptr) {
      *sq_torque_integral = h / 6.0 * (u_.squaredNorm() + 2.0 * u2.squaredNorm() +
                                       2.0 * u3.squaredNorm() + u4.squaredNorm());
    }
    return {x0.q + h / 6.0 * (x0.qd + 2.0 * x2.qd + 2.0 * x3.qd + x4.qd),
            x0.qd + h / 6.0 * (a0 + 2.0 * a2 + 2.0 * a3 + a4)};
  }
  // The whole robot's centre of mass (stance ankle at the origin) and its
  // velocity: the links' (model.h), weighted by the simulated robot's masses.
  void CentreOfMass(const RobotState& x, Vec2<double>* position, Vec2<double>* velocity) const;
  // Where the points the checks look at are, from one evaluation of the link
  // angles' sines and cosines: p = sum_i c_i (sin theta_i, cos theta_i) with
  // the model's coefficients (model.h).  BipedModel::Position would evaluate
  // them once per point.
  struct Placement {
    double stance_knee_y, hip_x, hip_y, torso_top_y, swing_knee_y, swing_foot_x, swing_foot_y;
  };
  Placement Place(const Vec5<double>& q) const {
    const Vec5<double> theta = BipedModel::AbsoluteAngles(q);
    Vec5<double> sin_theta, cos_theta;
    for (int i = 0; i < kNumJoints; ++i) {
      sin_theta(i) = std::sin(theta(i));
      cos_theta(i) = std::cos(theta(i));
    }
    auto coefficients = [&](Point p) {
      return Eigen::Map<const Vec5<double>>(model_.PointCoefficients(p).data());
    };
    Placement at;
    at.stance_knee_y = coefficients(Point::kStanceKnee).dot(cos_theta);
    at.hip_x = coefficients(Point::kHip).dot(sin_theta);
    at.hip_y = coefficients(Point::kHip).dot(cos_theta);
    at.torso_top_y = coefficients(Point::kTorsoTop).dot(cos_theta);
    at.swing_knee_y = coefficients(Point::kSwingKnee).dot(cos_theta);
    at.swing_foot_x = coefficients(Point::kSwingFoot).dot(sin_theta);
    at.swing_foot_y = coefficients(Point::kSwingFoot).dot(cos_theta);
    return at;
  }
  double SwingFootHeight(const Vec5<double>& q) const {
    return model_.Position(Point::kSwingFoot, q)(1);
  }

  // --- the loop's pieces --------------------------------------------------------
  // Calls the controller at t_ with the current state; records the row.
  // Returns false (and marks the fall) on a non-finite torque.
  bool CallController();
  // Integrates from t_ to t_target with u_ and force_ held, handling impacts
  // and falls.  Returns false on a fall.
  bool IntegrateTo(double t_target);
  // Checks the current state (t_, x_ with a_ and at_); updates the
  // statistics and the arming.  Returns false on a fall.
  bool CheckState();
  void Fall(double t, FallReason reason, const std::string& detail);
  // Finds the impact inside the step from (t0, x0) of length h: returns tau.
  double LocateImpact(double t0, const RobotState& x0, const Vec5<double>& a0, double h) const;
  // Applies eq. 6 to the current (pre-impact) state.  Returns false on a
  // fall (an impact the contact model cannot produce).
  bool ApplyImpact();
  // The row's positions, velocities and pitch at the current state.
  // The row of the current state: time, labels, q, qd, u, kinematics and
  // (if forces_valid: the acceleration is finite) the ground reaction.
  void FillStateRow(bool forces_valid, TimeSeriesRow* row) const;
  void FillKinematics(TimeSeriesRow* row) const;
  // Ends the current row's interval at t: its fx_ext is the mean force.
  void CloseRowInterval(double t);
  // Keeps the world hip x of the last kMeanSpeedWindow_s (and one sample
  // before), for mean_speed_last_2s.
  void RecordHip(double t, const Placement& at) {
    hip_history_.emplace_back(t, stance_foot_x_ + at.hip_x);
    while (hip_history_.size() > 2 && hip_history_[1].first <= t - kMeanSpeedWindow_s) {
      hip_history_.pop_front();
    }
  }
  double MeanSpeedLast2s() const;

  const SimulationOptions& options_;
  const BipedModel model_;
  const std::optional<RobotState> poincare_reference_;
  Controller* const controller_;
  const bool continuous_;  // controller_->continuous()
  const double push_force_n_;
  const StateBounds bounds_;
  double push_start_s_ = 0.0, push_end_s_ = 0.0, end_s_ = 0.0;

  // The state of the run.
  double t_ = 0.0;
  RobotState x_;
  bool left_leg_in_stance_ = true;
  double stance_foot_x_ = 0.0;
  double last_impact_s_ = 0.0;
  bool armed_ = false;
  long grid_k_ = 0;  // the last grid call was at GridTime(grid_k_)
  // The torque: held from the last call, or (continuous_) the law at x_.
  Vec5<double> u_ = Vec5<double>::Zero();
  Vec2<double> force_ = Vec2<double>::Zero();
  Vec5<double> a_ = Vec5<double>::Zero();  // qdd at (x_, u_, force_)
  Placement at_{};                         // the points at x_
  // The open row's interval: its start and the impulse delivered since.
  double row_start_s_ = 0.0;
  double row_impulse_ns_ = 0.0;
  double last_f1v_ = 0.0;  // at the last checked state
  std::deque<std::pair<double, double>> hip_history_;  // (t, world hip x)

  SimulationResult result_;
};

void Run::Fall(double t, FallReason reason, const std::string& detail) {
  result_.fell = true;
  result_.fall_reason = reason;
  result_.fall_time_s = t;
  result_.fall_detail = detail;
}

bool Run::CallController() {
  if (!result_.rows.empty()) CloseRowInterval(t_);
  const ControllerInput in = InputAt(t_, x_);
  const auto begin = std::chrono::steady_clock::now();
  u_ = controller_->Compute(in);
  const auto end = std::chrono::steady_clock::now();
  result_.solve_us.push_back(std::chrono::duration<double, std::micro>(end - begin).count());
  force_ = HipForce(t_);
  const bool finite = AllFinite(u_);
  if (finite) a_ = Acceleration(x_);

  TimeSeriesRow row;
  FillStateRow(finite, &row);
  result_.rows.push_back(row);
  row_start_s_ = t_;
  row_impulse_ns_ = 0.0;
  if (!finite) {
    std::ostringstream s;
    s << controller_->name() << " returned u = " << u_.transpose();
    Fall(t_, FallReason::kNan, s.str());
    return false;
  }
  return true;
}

void Run::FillStateRow(bool forces_valid, TimeSeriesRow* row) const {
  row->t = t_;
  row->left_leg_in_stance = left_leg_in_stance_;
  row->steps = result_.steps;
  row->q = x_.q;
  row->qd = x_.qd;
  row->u = u_;
  FillKinematics(row);
  if (forces_valid) {
    const Vec2<double> f1 = model_.GroundReaction(x_.q, x_.qd, a_, force_);
    row->f1h = f1(0);
    row->f1v = f1(1);
    row->xcop = -u_(0) / f1(1);
  } else {
    row->f1h = row->f1v = row->xcop = std::numeric_limits<double>::quiet_NaN();
  }
}

void Run::FillKinematics(TimeSeriesRow* row) const {
  row->hip_x_rel = at_.hip_x;
  row->hip_x = stance_foot_x_ + at_.hip_x;
  row->hip_y = at_.hip_y;
  row->hip_vx = model_.Velocity(Point::kHip, x_.q, x_.qd)(0);
  Vec2<double> com, com_velocity;
  CentreOfMass(x_, &com, &com_velocity);
  row->com_x_rel = com(0);
  row->com_x = stance_foot_x_ + com(0);
  row->com_y = com(1);
  row->com_vx = com_velocity(0);
  row->com_vy = com_velocity(1);
  row->stance_foot_x = stance_foot_x_;
  row->swing_foot_y = at_.swing_foot_y;
  row->fx_ext = force_(0);
  const ThighPitch pitch = LeftThighPitch(x_.q, x_.qd, left_leg_in_stance_);
  row->pitch = pitch.pitch_rad;
  row->pitch_rate = pitch.rate_radps;
}

void Run::CentreOfMass(const RobotState& x, Vec2<double>* position,
                       Vec2<double>* velocity) const {
  const ModelParameters& p = model_.parameters();
  const double mass_kg[kNumJoints] = {p.calf.mass_kg, p.thigh.mass_kg, p.torso.mass_kg,
                                      p.thigh.mass_kg, p.calf.mass_kg};
  position->setZero();
  velocity->setZero();
  for (int k = 0; k < kNumJoints; ++k) {
    *position += mass_kg[k] * model_.Position(LinkCom(k), x.q);
    *velocity += mass_kg[k] * model_.Velocity(LinkCom(k), x.q, x.qd);
  }
  *position /= model_.total_mass_kg();
  *velocity /= model_.total_mass_kg();
}

void Run::CloseRowInterval(double t) {
  CHECK(!result_.rows.empty());
  const double length = t - row_start_s_;
  if (length > 0.0) result_.rows.back().fx_ext = row_impulse_ns_ / length;
}

bool Run::CheckState() {
  const double t = t_;
  const RobotState& x = x_;
  const Vec5<double>& a = a_;
  const Placement& y = at_;
  if (!AllFinite(x.q) || !AllFinite(x.qd) || !AllFinite(a)) {
    Fall(t, FallReason::kNan, "non-finite state");
    return false;
  }
  // The arming rule (simulator.h).
  if (!armed_) {
    if (y.swing_foot_y > options_.fall.arming_height_m) {
      armed_ = true;
    } else if (y.swing_foot_y < -options_.fall.scuff_depth_m) {
      std::string detail = Describe("swing foot height", y.swing_foot_y, "m");
      // A swing foot that left the last impact moving down: the impact map's
      // assumption that the old stance foot lifts off failed there (the
      // robot would stay in double support, which the model of eq. 4-6 has
      // not), so the scuffing is the model's limit rather than the swing.
      if (!result_.impacts.empty()) {
        const ImpactRecord& last = result_.impacts.back();
        if (last.old_stance_foot_velocity(1) <= 0.0) {
          std::ostringstream why;
          why << "; the impact at " << last.t << " s left the old stance foot moving down ("
              << Describe("vy", last.old_stance_foot_velocity(1), "m/s")
              << "): no lift-off, the impact map's assumption failed";
          detail += why.str();
        }
      }
      Fall(t, FallReason::kScuffing, detail);
      return false;
    }
  }
  if (y.hip_y < options_.fall.min_hip_height_m) {
    Fall(t, FallReason::kHipTooLow, Describe("hip height", y.hip_y, "m"));
    return false;
  }
  if (y.stance_knee_y <= 0.0 || y.swing_knee_y <= 0.0) {
    Fall(t, FallReason::kKneeTouchedGround,
         Describe("knee height", std::min(y.stance_knee_y, y.swing_knee_y), "m"));
    return false;
  }
  if (y.torso_top_y <= 0.0) {
    Fall(t, FallReason::kTorsoTouchedGround, Describe("torso top height", y.torso_top_y, "m"));
    return false;
  }
  const double margin = options_.fall.joint_limit_margin_rad;
  for (int i = 0; i < kNumJoints; ++i) {
    if (x.q(i) < bounds_.q_min(i) - margin || x.q(i) > bounds_.q_max(i) + margin) {
      std::ostringstream s;
      s << "q" << i + 1 << " = " << x.q(i) << " rad, Table 2 allows [" << bounds_.q_min(i)
        << ", " << bounds_.q_max(i) << "] and the margin is " << margin;
      Fall(t, FallReason::kJointOutOfBounds, s.str());
      return false;
    }
  }
  // Contact at the stance foot: the reaction that keeps it pinned (model.h).
  const Vec2<double> f1 = model_.GroundReaction(x.q, x.qd, a, force_);
  const bool unilateral = options_.fall.contact == ContactModel::kUnilateral;
  const bool push = force_(0) != 0.0;
  last_f1v_ = f1(1);
  result_.min_f1v = std::min(result_.min_f1v, f1(1));
  if (push) result_.min_f1v_push = std::min(result_.min_f1v_push, f1(1));
  if (!(f1(1) > 0.0)) {
    if (unilateral) {
      Fall(t, FallReason::kStanceFootLiftOff, Describe("f1v", f1(1), "N"));
      return false;
    }
    if (std::isnan(result_.first_pull_time_s)) result_.first_pull_time_s = t;
    return true;  // pinned: held down; no friction ratio or CoP to speak of
  }
  const double ratio = std::abs(f1(0)) / f1(1);
  if (unilateral && ratio > options_.fall.friction_mu) {
    std::ostringstream s;
    s << "|f1h| / f1v = " << ratio << " (f1 = " << f1.transpose() << " N) > mu = "
      << options_.fall.friction_mu;
    Fall(t, FallReason::kSlip, s.str());
    return false;
  }
  result_.max_friction_ratio = std::max(result_.max_friction_ratio, ratio);
  if (push) {
    result_.max_friction_ratio_push = std::max(result_.max_friction_ratio_push, ratio);
  } else {
    result_.max_friction_ratio_no_push = std::max(result_.max_friction_ratio_no_push, ratio);
  }
  result_.max_abs_xcop = std::max(result_.max_abs_xcop, std::abs(u_(0) / f1(1)));
  return true;
}

double Run::LocateImpact(double t0, const RobotState& x0, const Vec5<double>& a0,
                         double h) const {
  // g(0) > 0 >= g(h).  Illinois: regula falsi that halves the weight of an
  // end point kept twice, so that the bracket itself shrinks.
  double lo = 0.0, hi = h;
  double g_lo = SwingFootHeight(x0.q);
  double g_hi = SwingFootHeight(Rk4Step(t0, x0, a0, h).q);
  CHECK_GT(g_lo, 0.0);
  CHECK_LE(g_hi, 0.0);
  int side = 0;
  for (int it = 0; it < kMaxEventIterations && hi - lo > options_.event_time_tolerance_s;
       ++it) {
    double tau = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
    if (!(tau > lo && tau < hi)) tau = 0.5 * (lo + hi);
    const double g = SwingFootHeight(Rk4Step(t0, x0, a0, tau).q);
    if (g > 0.0) {
      lo = tau;
      g_lo = g;
      if (side == -1) g_hi *= 0.5;
      side = -1;
    } else {
      hi = tau;
      g_hi = g;
      if (side == 1) g_lo *= 0.5;
      side = 1;
    }
    if (g == 0.0) break;
  }
  // The end where the foot is on or just below the ground: the impact
  // happens there, never before the foot arrives.
  return hi;
}

bool Run::ApplyImpact() {
  const double t = t_;
  const ImpactResult<double> impact = model_.Impact(x_.q, x_.qd);
  ImpactRecord record;
  record.t = t;
  record.minus = x_;
  record.plus = {impact.q_plus, impact.qd_plus};
  record.swing_foot_height_m = at_.swing_foot_y;
  record.swing_foot_vy_mps = model_.Velocity(Point::kSwingFoot, x_.q, x_.qd)(1);
  record.impulse = impact.impulse;
  record.old_stance_foot_velocity = impact.old_stance_foot_velocity;
  record.step_length_m = at_.swing_foot_x;
  if (poincare_reference_) {
    Eigen::Matrix<double, 10, 1> error;
    error << impact.q_plus - poincare_reference_->q, impact.qd_plus - poincare_reference_->qd;
    record.poincare_error = error.norm();
  }
  result_.impacts.push_back(record);

  // eq. 6: relabel, swap the legs, move the stance foot to the impact point.
  stance_foot_x_ += record.step_length_m;
  left_leg_in_stance_ = !left_leg_in_stance_;
  x_ = record.plus;
  at_ = Place(x_.q);
  a_ = Acceleration(x_);  // the held torque, until the controller is called
  last_impact_s_ = t;
  armed_ = false;
  ++result_.steps;

  const bool unilateral = options_.fall.contact == ContactModel::kUnilateral;
  if (!(impact.impulse(1) > 0.0)) {
    if (unilateral) {
      Fall(t, FallReason::kImpactPullsGround,
           Describe("vertical impulse", impact.impulse(1), "N*s"));
      return false;
    }
    if (std::isnan(result_.first_pull_time_s)) result_.first_pull_time_s = t;
    return true;
  }
  const double ratio = std::abs(impact.impulse(0)) / impact.impulse(1);
  result_.max_impact_friction_ratio = std::max(result_.max_impact_friction_ratio, ratio);
  if (unilateral && ratio > options_.fall.friction_mu) {
    std::ostringstream s;
    s << "impact |Ix| / Iy = " << ratio << " (impulse " << impact.impulse.transpose()
      << " N*s) > mu = " << options_.fall.friction_mu;
    Fall(t, FallReason::kImpactSlip, s.str());
    return false;
  }
  return true;
}

bool Run::IntegrateTo(double t_target) {
  if (!CheckState()) return false;
  while (t_ < t_target) {
    const double t_begin = t_;
    const double span_in_steps = (t_target - t_begin) / options_.integration_step_s;
    // At most kMaxControlPeriod_s / kMinIntegrationStep_s = 1e8 steps
    // (ValidateOptions): the count fits a long.
    const long n = std::max(1L, static_cast<long>(std::ceil(span_in_steps - kStepCountSlack)));
    const double h = (t_target - t_begin) / n;
    bool impact = false;
    for (long s = 1; s <= n; ++s) {
      const double t_end = s == n ? t_target : t_begin + s * h;
      const double step = t_end - t_;
      double sq_torque_integral = 0.0;
      RobotState x = Rk4Step(t_, x_, a_, step, &sq_torque_integral);
      double t_new = t_end;
      Placement at = Place(x.q);
      if (armed_ && at.swing_foot_y <= 0.0) {
        const double tau = LocateImpact(t_, x_, a_, step);
        x = Rk4Step(t_, x_, a_, tau, &sq_torque_integral);
        at = Place(x.q);
        t_new = tau == step ? t_end : std::min(t_ + tau, t_end);
        impact = true;
      }
      if (!AllFinite(x.q) || !AllFinite(x.qd)) {
        Fall(t_, FallReason::kNan, "the integration step gave a non-finite state");
        return false;
      }
      const double dt = t_new - t_;
      // A held torque: u^T u dt exactly (the same as sq_torque_integral, up
      // to rounding).
      result_.sum_sq_torque += continuous_ ? sq_torque_integral : u_.squaredNorm() * dt;
      row_impulse_ns_ += force_(0) * dt;
      ++result_.integration_steps;
      x_ = x;
      at_ = at;
      t_ = t_new;
      if (continuous_) u_ = TorqueAt(t_, x_);
      a_ = Acceleration(x_);
      if (!CheckState()) return false;
      if (!(last_f1v_ > 0.0)) result_.pull_time_s += dt;
      RecordHip(t_, at_);
      if (impact) break;
    }
    if (impact) {
      if (!ApplyImpact()) return false;
      RecordHip(t_, at_);
      if (!CallController()) return false;
      if (!CheckState()) return false;
    }
  }
  return true;
}

double Run::MeanSpeedLast2s() const {
  if (hip_history_.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const double t_end = hip_history_.back().first;
  const double t_begin = std::max(hip_history_.front().first, t_end - kMeanSpeedWindow_s);
  if (!(t_end > t_begin)) return std::numeric_limits<double>::quiet_NaN();
  // The hip's world x is continuous (also across impacts): interpolate it
  // linearly between integration steps at t_begin.
  auto it = std::lower_bound(
      hip_history_.begin(), hip_history_.end(), t_begin,
      [](const std::pair<double, double>& p, double t) { return p.first < t; });
  double x_begin = it->second;
  if (it != hip_history_.begin() && it->first > t_begin) {
    const auto& p0 = *(it - 1);
    const double w = (t_begin - p0.first) / (it->first - p0.first);
    x_begin = p0.second + w * (it->second - p0.second);
  }
  return (hip_history_.back().second - x_begin) / (t_end - t_begin);
}

SimulationResult Run::Execute(const InitialState& start) {
  x_ = start.state;
  left_leg_in_stance_ = start.left_leg_in_stance;
  stance_foot_x_ = start.stance_foot_x_m;
  t_ = 0.0;
  grid_k_ = 0;
  result_.rows.reserve(static_cast<size_t>(end_s_ / options_.control_period_s) + 64);
  at_ = Place(x_.q);
  RecordHip(t_, at_);

  bool alive = AllFinite(x_.q) && AllFinite(x_.qd);
  if (!alive) Fall(t_, FallReason::kNan, "non-finite initial state");
  if (alive) alive = CallController();
  while (alive && t_ < end_s_) {
    const double t_target = NextBreakpoint(t_);
    alive = IntegrateTo(t_target);
    if (!alive) break;
    // A push edge: the same state, a new force.
    const Vec2<double> force = HipForce(t_);
    if (force != force_) {
      force_ = force;
      a_ = Acceleration(x_);
    }
    if (t_ == GridTime(grid_k_ + 1)) {
      ++grid_k_;
      if (t_ < end_s_) alive = CallController();
    }
  }

  // The final state as the last row (the torque held into it, for no time).
  if (result_.rows.empty() || result_.rows.back().t != t_) {
    CloseRowInterval(t_);
    TimeSeriesRow row = result_.rows.empty() ? TimeSeriesRow() : result_.rows.back();
    FillStateRow(/*forces_valid=*/true, &row);
    result_.rows.push_back(row);
  }
  result_.duration_s = t_;
  result_.mean_speed_last_2s = MeanSpeedLast2s();
  return std::move(result_);
}

}  // namespace

namespace internal {

Vec5<double> SolveSymmetricPositiveDefinite(const Mat5<double>& m, const Vec5<double>& b) {
  // M = L D L^T with L unit lower triangular; below the diagonal a holds
  // a_ij = l_ij d_j, on it d_j:
  //   a_ij = m_ij - sum_{k<j} a_ik a_jk / d_k          (i >= j)
  // then L y = b, D z = y, L^T x = z.  No square roots, one division per
  // column, and loops the compiler unrolls completely (4x faster than the
  // same loops rolled).  A matrix that is not positive definite gives a zero
  // or negative pivot and, at worst, a non-finite result, which the
  // simulator reports as a fall.
  constexpr int n = kNumJoints;
  Mat5<double> a;
  Vec5<double> d_inverse;
#pragma GCC unroll 5
  for (int j = 0; j < n; ++j) {
#pragma GCC unroll 5
    for (int i = j; i < n; ++i) {
      double s = m(i, j);
#pragma GCC unroll 5
      for (int k = 0; k < j; ++k) s -= a(i, k) * d_inverse(k) * a(j, k);
      a(i, j) = s;
    }
    d_inverse(j) = 1.0 / a(j, j);
  }
  Vec5<double> x = b;
#pragma GCC unroll 5
  for (int i = 0; i < n; ++i) {
#pragma GCC unroll 5
    for (int k = 0; k < i; ++k) x(i) -= a(i, k) * d_inverse(k) * x(k);
  }
#pragma GCC unroll 5
  for (int i = n - 1; i >= 0; --i) {
    x(i) *= d_inverse(i);
#pragma GCC unroll 5
    for (int k = i + 1; k < n; ++k) x(i) -= a(k, i) * d_inverse(i) * x(k);
  }
  return x;
}

Vec5<double> SimulatorForwardDynamics(const BipedModel& model, const Vec5<double>& q,
                                      const Vec5<double>& qd, const Vec5<double>& u,
                                      const Vec2<double>& f_hip) {
  Mat5<double> m;
  Vec5<double> h;
  model.MassMatrixAndBias(q, qd, &m, &h);
  Vec5<double> rhs = u - h;
  if (f_hip(0) != 0.0 || f_hip(1) != 0.0) {
    rhs += model.Jacobian(Point::kHip, q).transpose() * f_hip;
  }
  return SolveSymmetricPositiveDefinite(m, rhs);
}

}  // namespace internal

const char* ContactModelName(ContactModel contact) {
  switch (contact) {
    case ContactModel::kUnilateral: return "unilateral";
    case ContactModel::kPinned: return "pinned";
  }
  return "unknown";
}

const char* FallReasonName(FallReason reason) {
  switch (reason) {
    case FallReason::kNone: return "none";
    case FallReason::kNan: return "nan";
    case FallReason::kHipTooLow: return "hip_too_low";
    case FallReason::kKneeTouchedGround: return "knee_touched_ground";
    case FallReason::kTorsoTouchedGround: return "torso_touched_ground";
    case FallReason::kStanceFootLiftOff: return "stance_foot_lift_off";
    case FallReason::kSlip: return "slip";
    case FallReason::kImpactSlip: return "impact_slip";
    case FallReason::kImpactPullsGround: return "impact_pulls_ground";
    case FallReason::kJointOutOfBounds: return "joint_out_of_bounds";
    case FallReason::kScuffing: return "scuffing";
  }
  return "unknown";
}

namespace {

// The options' ranges, each with its reason.
// A run far beyond a day of walking, or more rows than memory holds
// comfortably (a row is ~0.4 kB), or more RK4 steps than a half hour of
// computing, is a typo.
constexpr double kMaxDuration_s = 1e5;
constexpr double kMaxRows = 1e7;
constexpr double kMaxIntegrationSteps = 1e9;
// Below 0.1 us the RK4 error is round-off; a control period below 10 us or
// above 10 s is not a sampled controller.
constexpr double kMinIntegrationStep_s = 1e-7;
constexpr double kMinControlPeriod_s = 1e-5;
constexpr double kMaxControlPeriod_s = 10.0;
// 1000 times the paper's 40 N*s push; the push's length is at least 1 us.
constexpr double kMaxImpulse_ns = 4e4;
constexpr double kMinImpulseDuration_s = 1e-6;
constexpr double kMaxTorsoMassScale = 100.0;

// A check of one option: `ok` or the field and what is valid.
std::optional<OptionError> Range(bool ok, const char* field, const std::string& valid,
                                 double value) {
  if (ok) return std::nullopt;
  return OptionError{field, "must be " + valid + ", got " + FormatShort(value)};
}

}  // namespace

std::optional<OptionError> ValidateOptions(const SimulationOptions& o) {
  const FallCriteria& f = o.fall;
  const std::string max_duration = FormatShort(kMaxDuration_s);
  for (const std::optional<OptionError>& error : {
           Range(o.duration_s > 0.0 && o.duration_s <= kMaxDuration_s, "duration_s",
                 "in (0, " + max_duration + "] s", o.duration_s),
           Range(o.control_period_s >= kMinControlPeriod_s &&
                     o.control_period_s <= kMaxControlPeriod_s,
                 "control_period_s",
                 "in [" + FormatShort(kMinControlPeriod_s) + ", " +
                     FormatShort(kMaxControlPeriod_s) + "] s",
                 o.control_period_s),
           Range(o.duration_s / o.control_period_s <= kMaxRows, "control_period_s",
                 "at least duration_s / " + FormatShort(kMaxRows) + " (rows of the time series)",
                 o.control_period_s),
           Range(o.integration_step_s >= kMinIntegrationStep_s &&
                     o.integration_step_s <= kMaxIntegrationStep_s,
                 "integration_step_s",
                 "in [" + FormatShort(kMinIntegrationStep_s) + ", " +
                     FormatShort(kMaxIntegrationStep_s) + "] s",
                 o.integration_step_s),
           Range(o.duration_s / o.integration_step_s <= kMaxIntegrationSteps,
                 "integration_step_s",
                 "at least duration_s / " + FormatShort(kMaxIntegrationSteps) + " (RK4 steps)",
                 o.integration_step_s),
           Range(std::abs(o.impulse_ns) <= kMaxImpulse_ns, "impulse_ns",
                 "in [-" + FormatShort(kMaxImpulse_ns) + ", " + FormatShort(kMaxImpulse_ns) +
                     "] N*s",
                 o.impulse_ns),
           Range(o.impulse_time_s >= 0.0 && o.impulse_time_s <= kMaxDuration_s, "impulse_time_s",
                 "in [0, " + max_duration + "] s", o.impulse_time_s),
           Range(o.impulse_duration_s >= kMinImpulseDuration_s &&
                     o.impulse_duration_s <= kMaxDuration_s,
                 "impulse_duration_s",
                 "in [" + FormatShort(kMinImpulseDuration_s) + ", " + max_duration + "] s",
                 o.impulse_duration_s),
           Range(o.torso_mass_scale > 0.0 && o.torso_mass_scale <= kMaxTorsoMassScale,
                 "torso_mass_scale", "in (0, " + FormatShort(kMaxTorsoMassScale) + "]",
                 o.torso_mass_scale),
           Range(o.event_time_tolerance_s >= 1e-15 && o.event_time_tolerance_s <= 1e-3,
                 "event_time_tolerance_s", "in [1e-15, 1e-3] s", o.event_time_tolerance_s),
           Range(f.friction_mu > 0.0, "friction_mu", "> 0 (inf: no slip checks)", f.friction_mu),
           Range(f.min_hip_height_m > 0.0 && f.min_hip_height_m <= 10.0, "min_hip_height_m",
                 "in (0, 10] m", f.min_hip_height_m),
           Range(f.joint_limit_margin_rad >= 0.0 && f.joint_limit_margin_rad <= 100.0,
                 "joint_limit_margin_rad", "in [0, 100] rad", f.joint_limit_margin_rad),
           Range(f.arming_height_m > 0.0 && f.arming_height_m <= 1.0, "arming_height_m",
                 "in (0, 1] m", f.arming_height_m),
           Range(f.scuff_depth_m >= 0.0 && f.scuff_depth_m <= 1.0, "scuff_depth_m",
                 "in [0, 1] m", f.scuff_depth_m)}) {
    if (error) return error;
  }
  return std::nullopt;
}

SimulationResult Simulate(const SimulationOptions& options, const InitialState& start,
                          const std::optional<RobotState>& poincare_reference,
                          Controller* controller) {
  const std::optional<OptionError> error = ValidateOptions(options);
  CHECK(!error) << error->field << ": " << error->message;
  CHECK(controller != nullptr);
  return Run(options, poincare_reference, controller).Execute(start);
}

SampleSummary Summarize(std::vector<double> samples) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (samples.empty()) return {nan, nan, nan};
  std::sort(samples.begin(), samples.end());
  const size_t n = samples.size();
  // Nearest rank: the smallest sample with at least p of them at or below.
  auto rank = [&](double p) {
    const size_t r = static_cast<size_t>(std::ceil(p * static_cast<double>(n)));
    return samples[std::min(n, std::max<size_t>(r, 1)) - 1];
  };
  return {rank(0.5), rank(0.99), samples.back()};
}

}  // namespace biped
