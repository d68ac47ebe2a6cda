// A gait library over walking speeds (docs/conventions.md, "Gait library")
// and the speed command that selects from it.
//
// The library is a folder with index.csv (vd_mps, T_s, ..., file; vd
// strictly ascending) and one gait file per speed, all with the same N.  The
// gait for a speed v between two of the library's speeds va < v < vb is the
// two gaits blended at equal phase: node k (t = k T / N) of the blend is
// (1 - w) node k of the first + w node k of the second, w = (v - va) /
// (vb - va), for q, qd, qdd and u alike, and T = (1 - w) Ta + w Tb.  At one
// of the library's speeds it is that gait, unchanged.
//
// A speed command is piecewise constant: "t0:v0,t1:v1,..." with t0 = 0 and
// the times strictly increasing; v_i holds on [t_i, t_{i+1}).
// SpeedCommandController hands the controller it wraps the gait of the
// commanded speed (Controller::SetReference): by default at the first impact
// at or after t_i (SpeedSwitch::kAtImpact: every step tracks one gait, from
// its post-impact state), or at the first call at or after t_i
// (kImmediate: mid-step; the controller's nearest-state match by the hip's
// x (§3.2) then finds the phase on the new gait, a time-indexed PD's
// reference jumps to the new gait's posture at the same time since impact).
#ifndef BIPED_GAIT_LIBRARY_H_
#define BIPED_GAIT_LIBRARY_H_

#include <memory>
#include <string>
#include <vector>

#include "biped/controller.h"
#include "biped/gait.h"

namespace biped {

struct GaitLibraryEntry {
  double vd_mps = 0.0;
  double T_s = 0.0;
  std::string file;  // as index.csv has it: relative to the folder
  Gait gait;
};

struct GaitLibrary {
  std::string dir;
  std::vector<GaitLibraryEntry> gaits;  // by vd_mps, strictly ascending
  double min_vd() const { return gaits.front().vd_mps; }
  double max_vd() const { return gaits.back().vd_mps; }
};

// index.csv's header row, exactly.
extern const char kGaitLibraryIndexHeader[];

// Reads <dir>/index.csv and every gait it names.  On failure returns false
// and sets *error to "<file>:<line>: <what is wrong>": an unreadable or
// malformed index (header, field count, a number, vd not strictly
// ascending, no gait), a missing or malformed gait file, a gait whose vd or
// T differ from its row (relative 1e-6) or whose N differs from the first
// gait's.
bool ReadGaitLibrary(const std::string& dir, GaitLibrary* library, std::string* error);

// The blend of two gaits with the same N at equal phase (see above), w in
// [0, 1].
Gait BlendGaits(const Gait& a, const Gait& b, double w);

// The gait for speed v in [min_vd, max_vd] (CHECK): the library's own at one
// of its speeds (|v - vd| <= 1e-9), else the blend of its two neighbours.
Gait GaitForSpeed(const GaitLibrary& library, double v_mps);

struct SpeedCommand {
  std::vector<double> t_s;    // t_s[0] = 0, strictly increasing
  std::vector<double> v_mps;  // finite, > 0
  // The index i of the piece holding at t: t_s[i] <= t < t_s[i + 1].
  int PieceAt(double t) const;
};

// Parses "t0:v0,t1:v1,..." (see above).  On failure returns false and sets
// *why (no flag name).
bool ParseSpeedCommand(const std::string& text, SpeedCommand* command, std::string* why);

// The gaits of a command's pieces, from a library (every speed in range:
// CHECK).
struct CommandedGaits {
  CommandedGaits(const GaitLibrary& library, const SpeedCommand& command);
  SpeedCommand command;
  std::vector<Gait> gaits;  // one per piece
};

enum class SpeedSwitch { kAtImpact, kImmediate };
const char* SpeedSwitchName(SpeedSwitch when);  // "impact", "immediate"

// Wraps a controller built on gaits->gaits[0] and switches its reference to
// each piece's gait as the command says.  `gaits` must outlive it.
class SpeedCommandController : public Controller {
 public:
  SpeedCommandController(std::unique_ptr<Controller> inner, const CommandedGaits* gaits,
                         SpeedSwitch when = SpeedSwitch::kAtImpact);

  std::string name() const override { return inner_->name(); }
  bool continuous() const override { return inner_->continuous(); }
  Vec5<double> Compute(const ControllerInput& in) override;
  // The inner controller's fields, then speed_command ([[t_s, v_mps], ...]),
  // speed_command_switch (its SpeedSwitchName) and speed_command_switches
  // (the reference changes made, with their times: speed_command_switch_times).
  void WriteSummaryFields(JsonWriter* json) const override;
  int switches() const { return switches_; }
  const std::vector<double>& switch_times() const { return switch_times_; }

 private:
  std::unique_ptr<Controller> inner_;
  const CommandedGaits* gaits_;
  SpeedSwitch when_;
  int piece_ = 0;
  int switches_ = 0;
  int last_steps_ = 0;
  std::vector<double> switch_times_;
};

}  // namespace biped

#endif  // BIPED_GAIT_LIBRARY_H_
