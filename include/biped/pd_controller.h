// The PD servo baseline of the paper's §4.4: every joint tracks the optimal
// gait with a stiff PD law,
//
//   u_i = sat_i( Kp (q*_i(s) - q_i) + Kd (qd*_i(s) - qd_i) [+ u*_i(s)] ),
//
// where (q*, qd*, u*)(s) is the gait (InterpolateGait) at the time since the
// last impact s, Kp = 1000 and Kd = 10 for all joints (§4.4), and sat_i clips
// to TorqueBounds::Control() (|u1| <= 50 N*m at the ankle, |u_i| <= 500 N*m
// elsewhere, §4).  The gait is indexed by time, so a step that lasts longer
// than the gait's T keeps tracking the gait's final (pre-impact) state
// q*(N), qd*(N) (InterpolateGait clamps s to [0, T]) until the swing foot
// lands.
//
// The feedforward term u*(s) (the gait's own torque) is optional; the paper
// does not say whether its PD servo has one.  It is on by default: the
// paper's PD walks for 6 s without a push, and on the gaits we have only the
// feedforward variant walks at all (without it the servo lags the gait by
// u*/Kp, up to 0.065 rad at the stance hip, and the first impact lands far
// from the gait; README, "PD servo").
#ifndef BIPED_PD_CONTROLLER_H_
#define BIPED_PD_CONTROLLER_H_

#include <optional>
#include <string>

#include "biped/bounds.h"
#include "biped/controller.h"
#include "biped/gait.h"
#include "biped/option_error.h"

namespace biped {

struct PdGains {
  // §4.4: "1000 as the proportional gains and 10 as the derivative gains for
  // all joints" (N*m/rad and N*m*s/rad).
  double kp = 1000.0;
  double kd = 10.0;
  // Adds the gait's torque u*(s) to the PD law (see the file comment).
  bool feedforward = true;

  // The first invalid field, or nothing: the gains are finite and >= 0.
  std::optional<OptionError> Validate() const;
};

class PdController : public Controller {
 public:
  // `gait` must outlive the controller; the gains must be valid (CHECK).
  PdController(const Gait& gait, const PdGains& gains,
               const TorqueBounds& limits = TorqueBounds::Control());

  std::string name() const override { return "pd"; }
  Vec5<double> Compute(const ControllerInput& in) override;
  void WriteSummaryFields(JsonWriter* json) const override;

 private:
  const Gait& gait_;
  const PdGains gains_;
  const TorqueBounds limits_;
  int saturated_calls_ = 0;  // calls where at least one torque was clipped
};

}  // namespace biped

#endif  // BIPED_PD_CONTROLLER_H_
