// The PD servo baseline of the paper's §4.4: every joint tracks the optimal
// gait with a stiff PD law,
//
//   u_i = sat_i( Kp (q*_i(s) - q_i) + Kd (qd*_i(s) - qd_i) [+ u*_i(s)] ),
//
// where (q*, qd*, u*)(s) is the gait at the phase s.  §4.4 gives the gains
// and little else: "each joint has a stiff PD controller to track the optimal
// gait.  We use 1000 as the proportional gains and 10 as the derivative gains
// for all joints."  What it leaves open is an option here (PdOptions), each
// with the sentence it reads: the servo's rate, the torque saturation sat_i,
// the feedforward u*(s), what indexes the reference (s), and the reference
// past the gait's end.  tools/experiments/pd_study.py measures every reading
// against §4.4's limits (17 N*s, +20 % torso); none comes within 25 % of
// both, so the defaults are the most faithful reading, not the closest one
// (README, "The PD servo's reading").
#ifndef BIPED_PD_CONTROLLER_H_
#define BIPED_PD_CONTROLLER_H_

#include <limits>
#include <optional>
#include <string>

#include "biped/controller.h"
#include "biped/gait.h"
#include "biped/gait_reference.h"
#include "biped/model.h"
#include "biped/option_error.h"

namespace biped {

// How often the servo acts.
enum class PdRate {
  // Sampled on the simulator's control grid (SimulationOptions::
  // control_period_s: 10 ms by default, 1 ms for a servo loop) and held in
  // between, like every controller of the simulator.
  kSampled,
  // A continuous law: the torque is part of the closed loop's right-hand
  // side, evaluated at every RK4 stage (Controller::continuous()).  Once per
  // RK4 step would only be the 1 ms sampled servo again (the step is 1 ms).
  kContinuous,
};
const char* PdRateName(PdRate rate);  // "sampled", "continuous"

// What indexes the reference.
enum class PdReference {
  // s = the time since the last impact.
  kTimeSinceImpact,
  // s = GaitReference::NearestTime(p_hip,x(q)): the gait's time whose posture
  // has the hip where the robot's is, as the RHC picks its nearest state
  // xo(t') (§3.2).
  kHipPhase,
};
const char* PdReferenceName(PdReference reference);  // "time", "hip_x"

// The reference once s is past the gait's T (a step that lasts longer than
// the gait's, or a hip ahead of the gait's last posture).
enum class PdPastEnd {
  // The gait's final (pre-impact) state q*(N), qd*(N), u*(N), held until the
  // swing foot lands (InterpolateGait clamps s to [0, T]).
  kHold,
  // The pre-impact motion continued, q*(N) + (s - T) qd*(N), qd*(N)
  // (GaitReference::StateAt, the RHC's reading); with kHipPhase, s goes past
  // T at the gait's final hip speed.
  kExtrapolate,
};
const char* PdPastEndName(PdPastEnd past_end);  // "hold", "extrapolate"

struct PdOptions {
  // §4.4: "We use 1000 as the proportional gains and 10 as the derivative
  // gains for all joints" (N*m/rad and N*m*s/rad).
  double kp = 1000.0;
  double kd = 10.0;
  // §4.4: "each joint has a stiff PD controller": no rate is given (§4's
  // "Tc is chosen as 10 ms" is the RHC's horizon).  Sampled by default: the
  // simulator's time series holds each row's torque to the next row
  // (docs/conventions.md), which a continuous law breaks; the report's PD
  // is this servo at 1 kHz (--control_period_s=0.001), which the PD study
  // measured with the same limits as the continuous law (README).
  PdRate rate = PdRate::kSampled;
  // §4: "umax and umin are the same as listed in Table 2, except for the
  // range of actuated ankle torque u1, which is [-50, 50]" is said of the
  // RHC; for the PD it may hold, or Table 2's 500, or nothing.  The default:
  // the same robot's actuators as the RHC's.  N*m, >= 0; +inf: no limit (0:
  // Table 2's passive ankle of the gait).
  double ankle_torque_limit_nm = 50.0;
  // Table 2: "umin -[0.0, 500, 500, 500, 500], umax [0.0, 500, 500, 500,
  // 500]" (the gait's), on u2..u5 (knees and hips).  N*m, > 0; +inf: none.
  double knee_hip_torque_limit_nm = 500.0;
  // §4.4: "to track the optimal gait": the gait's own torque u*(s) added to
  // the PD law, or not (without it no reading by time walks undisturbed).
  bool feedforward = true;
  // §4.4: "to track the optimal gait", against §4.1's "the proposed method
  // regulates the internal state of the robot instead of tracking the
  // trajectories of the optimal gait": by time, or by the phase the RHC uses.
  PdReference reference = PdReference::kTimeSinceImpact;
  // Not said: the gait ends at T.
  PdPastEnd past_end = PdPastEnd::kHold;

  // The first invalid field, or nothing: the gains finite and >= 0, the
  // ankle limit >= 0 and the knee/hip limit > 0 (either may be +inf).
  std::optional<OptionError> Validate() const;
};

class PdController : public Controller {
 public:
  // `gait` must outlive the controller; the options must be valid (CHECK).
  PdController(const Gait& gait, const PdOptions& options);

  std::string name() const override { return "pd"; }
  bool continuous() const override { return options_.rate == PdRate::kContinuous; }
  Vec5<double> Compute(const ControllerInput& in) override;
  // pd_kp, pd_kd, pd_rate, pd_ankle_torque_limit_nm and
  // pd_knee_hip_torque_limit_nm (null: none), pd_feedforward, pd_reference,
  // pd_past_end, pd_saturated_calls.
  void WriteSummaryFields(JsonWriter* json) const override;
  // The gait's reference, feedforward and end state become `gait`'s.
  bool SetReference(const Gait& gait, double vd_mps) override;

  // The phase s of the reference at this input (see PdReference, PdPastEnd).
  double Phase(const ControllerInput& in) const;

 private:
  void SetEnd(const Gait& gait);  // end_hip_x_, end_hip_vx_

  const Gait* gait_;
  const PdOptions options_;
  const BipedModel model_;  // Table 1: the controller's model, for p_hip,x
  GaitReference reference_;
  Vec5<double> u_max_;             // the saturation, +-u_max_
  double end_hip_x_ = 0.0;         // p_hip,x at the gait's end (m) ...
  double end_hip_vx_ = 0.0;        // ... and its rate there (m/s)
  int saturated_calls_ = 0;  // calls where at least one torque was clipped
};

}  // namespace biped

#endif  // BIPED_PD_CONTROLLER_H_
