// The interface between the hybrid simulator (simulator.h) and a walking
// controller: the PD servo baseline of the paper's §4.4 (pd_controller.h) and
// the receding horizon controller of §3.2 sit behind it.
//
// The simulator calls Compute() on the global grid t = k * control_period_s
// and once more just after each impact (with the relabelled post-impact
// state); the torque it returns is held constant until the next call (zero-
// order hold).  A continuous controller (continuous() true: a law u(t, x)
// with no rate of its own, such as an analog servo) is also called at every
// RK4 stage, so that its torque is part of the closed loop's right-hand side
// instead of being held.  A controller sees the state in the current stance
// labels (docs/conventions.md), never the world position of the robot.
#ifndef BIPED_CONTROLLER_H_
#define BIPED_CONTROLLER_H_

#include <string>

#include "biped/gait.h"
#include "biped/io.h"
#include "biped/model.h"

namespace biped {

struct ControllerInput {
  double t = 0.0;                    // global time, s
  double time_since_impact_s = 0.0;  // since the last impact (or since start)
  Vec5<double> q = Vec5<double>::Zero();   // current state in the current
  Vec5<double> qd = Vec5<double>::Zero();  // stance labels
  bool left_leg_in_stance = true;
  int steps = 0;  // completed steps (impacts so far)
};

class Controller {
 public:
  virtual ~Controller() = default;
  // Short name written to the summary: "pd", "rhc".
  virtual std::string name() const = 0;
  // Torques u1..u5 (N*m) to hold until the next call (at the input's state,
  // for a continuous controller).
  virtual Vec5<double> Compute(const ControllerInput& in) = 0;
  // True: evaluate Compute() at every RK4 stage (see above).
  virtual bool continuous() const { return false; }
  // Extra fields for the summary JSON (e.g. the RHC's largest dynamics
  // defect).  Called inside the summary object: write Key(...).Value(...)
  // pairs only.
  virtual void WriteSummaryFields(JsonWriter* /*json*/) const {}
  // Tracks `gait` (optimized for vd_mps) from the next call on, keeping the
  // controller's own state (the RHC's warm start and multipliers); `gait`
  // must outlive the controller.  False: this controller has no gait
  // reference to change (the speed command, gait_library.h).
  virtual bool SetReference(const Gait& /*gait*/, double /*vd_mps*/) { return false; }
};

}  // namespace biped

#endif  // BIPED_CONTROLLER_H_
