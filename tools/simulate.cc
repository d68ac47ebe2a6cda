// simulate: runs the hybrid closed loop of the paper's §4 (eq. 5-6) with one
// controller and writes the time series (CSV) and a summary (JSON), as
// docs/conventions.md specifies.  The summary is also printed on stdout.
//
//   simulate --controller=pd --gait=data/gait_vd0.5.csv --impulse_ns=17
//            --out_csv=run.csv --summary_json=run.json
//
// Exit codes (tool_common.h): 0 when the simulation ran to its end or to a
// fall (a fall is a result: the summary says "fell" and why); 1 when an
// output file could not be written; 2 for a bad flag or a bad gait file (one
// line on stderr naming it, no output file written).

#include <cmath>
#include <algorithm>
#include <initializer_list>
#include <iostream>
#include <optional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "biped/controller.h"
#include "biped/gait.h"
#include "biped/gait_library.h"
#include "biped/io.h"
#include "biped/model.h"
#include "biped/pd_controller.h"
#include "biped/rhc_controller.h"
#include "biped/simulation_output.h"
#include "biped/simulator.h"
#include "gflags/gflags.h"
#include "tool_common.h"

// The contract's flags (docs/conventions.md), with its defaults.
DEFINE_string(controller, "rhc", "controller: rhc | pd");
DEFINE_string(gait, "data/gait_vd0.5_experiment.csv",
              "gait file (docs/conventions.md): the reference of the controllers, the start "
              "state of --start=gait and the target of poincare_error");
DEFINE_double(duration_s, 6.0, "simulated time, s, in (0, 1e5]");
DEFINE_string(start, "gait",
              "initial state: gait (the gait's post-impact state, row 0) | rest (q = 0, "
              "qd = 0) | state (--q0, --qd0); the left leg is in stance at t = 0");
DEFINE_string(q0, "",
              "--start=state: the initial joint angles q1..q5, rad (5 finite numbers, |q| <= "
              "2 pi); required with --start=state, refused otherwise");
DEFINE_string(qd0, "",
              "--start=state: the initial joint velocities qd1..qd5, rad/s (5 finite numbers, "
              "|qd| <= 1e3); required with --start=state, refused otherwise");
DEFINE_double(impulse_ns, 0.0,
              "horizontal impulse on the hip, N*s (+x forward), in [-4e4, 4e4], delivered "
              "as a constant force over --impulse_duration_s");
DEFINE_double(impulse_time_s, 2.21, "start of the push, s, in [0, 1e5]");
DEFINE_double(torso_mass_scale, 1.0,
              "torso mass and inertia of the simulated robot relative to Table 1, in (0, 100]; "
              "the controllers keep Table 1");
DEFINE_double(control_period_s, 0.01,
              "controller period, s, in [1e-5, 10] (and at most 1e7 calls): calls at "
              "t = k * period and just after each impact");
DEFINE_string(out_csv, "", "time series output (CSV); empty: not written");
DEFINE_string(summary_json, "", "summary output (JSON); empty: stdout only");

// This tool's own flags.
DEFINE_double(impulse_duration_s, 0.01,
              "length of the push, s, in [1e-6, 1e5]; the force is impulse_ns / impulse_duration_s");
DEFINE_double(integration_step_s, biped::SimulationOptions().integration_step_s,
              "largest RK4 step, s, in [1e-7, 1e-3] (and at most 1e9 steps)");
DEFINE_string(contact, "unilateral",
              "stance foot contact: unilateral (it rests on the ground: f1v <= 0 is a fall, "
              "'stance_foot_lift_off', and so is slipping, see --friction_mu) | pinned (the "
              "paper's idealization: held whatever the force; the forces are only reported)");
DEFINE_double(friction_mu, biped::FallCriteria().friction_mu,
              "Coulomb friction coefficient at the stance foot (> 0), --contact=unilateral: "
              "|f1h| > mu f1v, or an impact impulse outside the cone, is a fall ('slip', "
              "'impact_slip'); inf disables both checks");
DEFINE_double(joint_limit_margin_rad, biped::FallCriteria().joint_limit_margin_rad,
              "a q_i farther than this outside Table 2's box is a fall, rad (>= 0, finite)");
DEFINE_double(gait_periodicity_tolerance, 1e-6,
              "largest accepted ||x(0) - Delta(x(N))||_inf of the gait (eq. 21), rad and "
              "rad/s");
// The PD's open choices (include/biped/pd_controller.h says which sentence of
// the paper each reads); the defaults are PdOptions'.
DEFINE_double(pd_kp, biped::PdOptions().kp, "PD proportional gain, N*m/rad (§4.4: 1000)");
DEFINE_double(pd_kd, biped::PdOptions().kd, "PD derivative gain, N*m*s/rad (§4.4: 10)");
DEFINE_string(pd_rate, biped::PdRateName(biped::PdOptions().rate),
              "PD servo rate: sampled (every --control_period_s, held in between) | "
              "continuous (the law evaluated at every RK4 stage)");
DEFINE_double(pd_ankle_torque_limit_nm, biped::PdOptions().ankle_torque_limit_nm,
              "PD's |u1| limit, N*m (>= 0; inf: none; §4's 50 is the RHC's)");
DEFINE_double(pd_knee_hip_torque_limit_nm, biped::PdOptions().knee_hip_torque_limit_nm,
              "PD's |u2..u5| limit, N*m (> 0; inf: none; Table 2: 500)");
DEFINE_bool(pd_feedforward, biped::PdOptions().feedforward,
            "add the gait's torque to the PD law");
DEFINE_string(pd_reference, biped::PdReferenceName(biped::PdOptions().reference),
              "what indexes the PD's reference on the gait: time (since the last impact) | "
              "hip_x (the gait's time with the hip where the robot's is, as the RHC's "
              "nearest state)");
DEFINE_string(pd_past_end, biped::PdPastEndName(biped::PdOptions().past_end),
              "the PD's reference past the gait's T: hold (the gait's final state) | "
              "extrapolate (the final motion continued)");
DEFINE_string(rhc_setting, "working",
              "the RHC's horizon and endpoint weights: working (Tc = 30 ms, Sf of §4 times "
              "1e4, the ankle's pair times its torque authority 50/500) | paper (Tc = 10 ms "
              "and Sf of §4 as printed, which falls; see README) | cost_to_go (Tc = 10 ms, the "
              "endpoint the gait's own cost-to-go of J1, no Sf)");
DEFINE_bool(rhc_cost_to_go_linear_term, true,
            "with --rhc_setting=cost_to_go: the cost-to-go's linear term g in the endpoint "
            "(false: g = 0, the gait the endpoint's minimizer)");
DEFINE_bool(rhc_cost_to_go_final_posture_fixed, true,
            "with --rhc_setting=cost_to_go: the cost-to-go of J1 with the stride ending at "
            "the gait's qf (eq. 20, the gait's problem; false: of J1 alone)");
DEFINE_bool(rhc_cost_to_go_ankle_torque_fixed, true,
            "with --rhc_setting=cost_to_go: the cost-to-go with the ankle's torque at the "
            "gait's (Table 2's u1 = 0; false: free in the expansion)");
DEFINE_bool(rhc_cost_to_go_active_boxes_held, true,
            "with --rhc_setting=cost_to_go: the joints the gait holds on Table 2's q box "
            "held there in the expansion (false: free)");
DEFINE_bool(rhc_cost_to_go_stage_gradient, true,
            "with --rhc_setting=cost_to_go: J1's first-order terms in the cost-to-go's "
            "recursion (false: dropped, the gait a stationary point of its Lagrangian)");
DEFINE_bool(rhc_cost_to_go_gait_torque_box, false,
            "with --rhc_setting=cost_to_go: the RHC's torque box the gait's (Table 2: u1 = 0, "
            "no ankle torque) instead of the controller's |u1| <= 50");
DEFINE_bool(rhc_cost_to_go_gait_fixed_point, true,
            "with --rhc_setting=cost_to_go: the cost-to-go's linear term corrected so that "
            "the gait's nominal torques solve the one-step problem on the gait "
            "(CostToGoExpansion::gait_fixed_point; false: J1's own gradient, which drives the "
            "robot off the gait)");
DEFINE_bool(rhc_cost_to_go_second_order, false,
            "with --rhc_setting=cost_to_go: DDP's second-order terms of the dynamics (the "
            "co-state's curvature) in the cost-to-go's recursion (false: Gauss-Newton)");
DEFINE_bool(rhc_cost_to_go_discounted, true,
            "with --rhc_setting=cost_to_go: the cost-to-go's recursion and endpoint "
            "discounted by eps (false: undiscounted, a diagnostic)");
DEFINE_double(rhc_horizon_s, -1,
              "override the RHC horizon Tc, s (> 0); default: the --rhc_setting's (working "
              "0.03, §4's 0.01)");
DEFINE_double(rhc_endpoint_scale, -1,
              "override the factor on Sf (> 0); default: the --rhc_setting's");
DEFINE_string(rhc_endpoint_weights, "1,1,1,1,1,0.001,0.001,0.001,0.001,0.001",
              "the diagonal of the RHC's Sf before scaling (10 numbers >= 0: q1..q5, then "
              "qd1..qd5; §4's values by default)");
DEFINE_string(gait_library, "",
              "a gait library folder (index.csv and its gaits, docs/conventions.md): the "
              "controllers track the gait of --speed_command's speed, blended between the "
              "library's two nearest; with --speed_command, instead of --gait");
DEFINE_string(speed_command, "",
              "the commanded speed, piecewise constant: t0:v0,t1:v1,... (s and m/s, t0 = 0, "
              "times strictly increasing, every v within the library's range); with "
              "--gait_library");
DEFINE_string(speed_command_switch, "impact",
              "when the reference becomes a new piece's gait: impact (at the first impact "
              "at or after the piece's time: each step tracks one gait) | immediate (at the "
              "first controller call at or after it, mid-step); with --speed_command");
DEFINE_int32(rhc_max_iterations, biped::RhcOptions().max_iterations,
             "Ceres iteration limit per RHC solve (>= 1); hits are counted in the summary");

namespace biped {
namespace {

SimulationOptions OptionsFromFlags() {
  SimulationOptions o;
  o.duration_s = FLAGS_duration_s;
  o.control_period_s = FLAGS_control_period_s;
  o.integration_step_s = FLAGS_integration_step_s;
  o.impulse_ns = FLAGS_impulse_ns;
  o.impulse_time_s = FLAGS_impulse_time_s;
  o.impulse_duration_s = FLAGS_impulse_duration_s;
  o.torso_mass_scale = FLAGS_torso_mass_scale;
  o.fall.friction_mu = FLAGS_friction_mu;
  o.fall.joint_limit_margin_rad = FLAGS_joint_limit_margin_rad;
  o.fall.contact = FLAGS_contact == "pinned" ? ContactModel::kPinned : ContactModel::kUnilateral;
  return o;
}

// The run's outputs, checked before anything runs (a typo in a path fails
// at once and writes nothing) and written together at the end.
OutputFiles Outputs() {
  OutputFiles outputs;
  outputs.Add("out_csv", FLAGS_out_csv);
  outputs.Add("summary_json", FLAGS_summary_json);
  return outputs;
}

// The state of --start=state, from --q0 and --qd0 (the same bounds as a gait
// file's cells, docs/conventions.md §8), or a one-line error naming the flag.
RobotState StateFromFlags() {
  RobotState state;
  const struct {
    const char* flag;
    const std::string& text;
    double bound;
    Vec5<double>* out;
  } parts[] = {{"q0", FLAGS_q0, 2.0 * M_PI, &state.q}, {"qd0", FLAGS_qd0, 1e3, &state.qd}};
  for (const auto& part : parts) {
    std::vector<double> values;
    std::string why;
    if (!tools::ParseFiniteList(part.text, kNumJoints, &values, &why)) {
      tools::FlagError(part.flag, why);
    }
    for (int i = 0; i < kNumJoints; ++i) {
      if (!(std::abs(values[i]) <= part.bound)) {
        tools::FlagError(part.flag, "value " + std::to_string(i + 1) + " (" +
                                        FormatDouble(values[i]) + ") must be in [-" +
                                        FormatDouble(part.bound) + ", " +
                                        FormatDouble(part.bound) + "]");
      }
      (*part.out)(i) = values[i];
    }
  }
  return state;
}

void ValidateFlags(const SimulationOptions& options) {
  if (const auto error = ValidateOptions(options)) {
    tools::FlagError(error->field, error->message);
  }
  if (FLAGS_controller != "pd" && FLAGS_controller != "rhc") {
    tools::FlagError("controller", "unknown controller '" + FLAGS_controller +
                                       "' (valid: rhc, pd)");
  }
  if (FLAGS_contact != "unilateral" && FLAGS_contact != "pinned") {
    tools::FlagError("contact",
                     "unknown contact '" + FLAGS_contact + "' (valid: unilateral, pinned)");
  }
  if (FLAGS_start != "gait" && FLAGS_start != "rest" && FLAGS_start != "state") {
    tools::FlagError("start", "unknown start '" + FLAGS_start + "' (valid: gait, rest, state)");
  }
  for (const char* flag : {"q0", "qd0"}) {
    const bool given = !gflags::GetCommandLineFlagInfoOrDie(flag).is_default;
    if (FLAGS_start == "state" && !given) {
      tools::FlagError(flag, "required with --start=state");
    }
    if (FLAGS_start != "state" && given) {
      tools::FlagError(flag, "only with --start=state (this run's start is '" + FLAGS_start +
                                 "')");
    }
  }
  if (FLAGS_start == "state") StateFromFlags();
  if (FLAGS_gait_library.empty() != FLAGS_speed_command.empty()) {
    tools::FlagError(FLAGS_gait_library.empty() ? "speed_command" : "gait_library",
                     std::string("only with --") +
                         (FLAGS_gait_library.empty() ? "gait_library" : "speed_command"));
  }
  if (FLAGS_speed_command.empty() &&
      !gflags::GetCommandLineFlagInfoOrDie("speed_command_switch").is_default) {
    tools::FlagError("speed_command_switch", "only with --speed_command");
  }
  if (!FLAGS_gait_library.empty() && !gflags::GetCommandLineFlagInfoOrDie("gait").is_default) {
    tools::FlagError("gait", "not with --gait_library (the library gives the gaits)");
  }
  if (!(FLAGS_gait_periodicity_tolerance > 0.0)) {
    tools::FlagError("gait_periodicity_tolerance", "must be > 0");
  }
  tools::CheckOutputs(Outputs());
}

Gait ReadPeriodicGait(const std::string& path) {
  Gait gait;
  std::string error;
  if (!ReadGaitFile(path, &gait, &error)) tools::InputError(error);
  // The gait was optimized with Table 1's model, whatever the simulated
  // robot is.
  const double periodicity = GaitPeriodicityError(BipedModel(), gait);
  if (!(periodicity <= FLAGS_gait_periodicity_tolerance)) {
    tools::InputError(path + ": not a periodic gait: ||x(0) - Delta(x(N))||_inf = " +
                      FormatDouble(periodicity) + " > --gait_periodicity_tolerance=" +
                      FormatDouble(FLAGS_gait_periodicity_tolerance));
  }
  return gait;
}

// The value of a choice flag by its name among `choices`, or a one-line
// error naming the flag and the valid names.
template <typename Choice>
Choice ParseChoice(const char* flag, const std::string& value,
                   std::initializer_list<Choice> choices, const char* (*name)(Choice)) {
  std::string valid;
  for (const Choice choice : choices) {
    if (value == name(choice)) return choice;
    valid += (valid.empty() ? "" : ", ") + std::string(name(choice));
  }
  tools::FlagError(flag, "unknown value '" + value + "' (valid: " + valid + ")");
}

PdOptions PdOptionsFromFlags() {
  PdOptions options;
  options.kp = FLAGS_pd_kp;
  options.kd = FLAGS_pd_kd;
  options.rate = ParseChoice("pd_rate", FLAGS_pd_rate,
                             {PdRate::kSampled, PdRate::kContinuous}, PdRateName);
  options.ankle_torque_limit_nm = FLAGS_pd_ankle_torque_limit_nm;
  options.knee_hip_torque_limit_nm = FLAGS_pd_knee_hip_torque_limit_nm;
  options.feedforward = FLAGS_pd_feedforward;
  options.reference =
      ParseChoice("pd_reference", FLAGS_pd_reference,
                  {PdReference::kTimeSinceImpact, PdReference::kHipPhase}, PdReferenceName);
  options.past_end = ParseChoice("pd_past_end", FLAGS_pd_past_end,
                                 {PdPastEnd::kHold, PdPastEnd::kExtrapolate}, PdPastEndName);
  if (const std::optional<OptionError> error = options.Validate()) {
    // Every field is the flag's name without "pd_".
    tools::FlagError("pd_" + error->field, error->message);
  }
  return options;
}

// Every gait of a library, read and checked as --gait's, or a one-line error
// naming the file (and line).
GaitLibrary ReadLibrary(const std::string& dir) {
  GaitLibrary library;
  std::string error;
  if (!ReadGaitLibrary(dir, &library, &error)) tools::InputError(error);
  for (const GaitLibraryEntry& entry : library.gaits) {
    const double periodicity = GaitPeriodicityError(BipedModel(), entry.gait);
    if (!(periodicity <= FLAGS_gait_periodicity_tolerance)) {
      tools::InputError(dir + "/" + entry.file +
                        ": not a periodic gait: ||x(0) - Delta(x(N))||_inf = " +
                        FormatDouble(periodicity) + " > --gait_periodicity_tolerance=" +
                        FormatDouble(FLAGS_gait_periodicity_tolerance));
    }
  }
  return library;
}

// --speed_command, every speed in the library's range, or a one-line error
// naming the flag.
SpeedCommand CommandFromFlags(const GaitLibrary& library) {
  SpeedCommand command;
  std::string why;
  if (!ParseSpeedCommand(FLAGS_speed_command, &command, &why)) {
    tools::FlagError("speed_command", why);
  }
  for (size_t i = 0; i < command.v_mps.size(); ++i) {
    const double v = command.v_mps[i];
    if (!(v >= library.min_vd() && v <= library.max_vd())) {
      tools::FlagError("speed_command",
                       "speed " + FormatShort(v) + " at t=" + FormatShort(command.t_s[i]) +
                           " outside the library's [" + FormatShort(library.min_vd()) + ", " +
                           FormatShort(library.max_vd()) + "] m/s (" + library.dir +
                           "/index.csv)");
    }
  }
  return command;
}

// The controller factory: one branch per --controller value.  `gait` must
// outlive the controller.
std::unique_ptr<Controller> MakeController(const std::string& name, const Gait& gait) {
  if (name == "pd") return std::make_unique<PdController>(gait, PdOptionsFromFlags());
  if (name == "rhc") {
    RhcOptions options;
    if (FLAGS_rhc_setting == "paper") {
      options = RhcOptions::PaperLiteral();
    } else if (FLAGS_rhc_setting == "cost_to_go") {
      options = RhcOptions::CostToGoSetting();
      options.cost_to_go.discounted = FLAGS_rhc_cost_to_go_discounted;
      options.cost_to_go_linear_term = FLAGS_rhc_cost_to_go_linear_term;
      options.cost_to_go.final_posture_fixed = FLAGS_rhc_cost_to_go_final_posture_fixed;
      options.cost_to_go.ankle_torque_fixed = FLAGS_rhc_cost_to_go_ankle_torque_fixed;
      options.cost_to_go.active_boxes_held = FLAGS_rhc_cost_to_go_active_boxes_held;
      options.cost_to_go.stage_gradient = FLAGS_rhc_cost_to_go_stage_gradient;
      options.cost_to_go.second_order = FLAGS_rhc_cost_to_go_second_order;
      options.cost_to_go.gait_fixed_point = FLAGS_rhc_cost_to_go_gait_fixed_point;
      if (FLAGS_rhc_cost_to_go_gait_torque_box) options.torque_bounds = TorqueBounds::Gait();
    } else if (FLAGS_rhc_setting != "working") {
      tools::FlagError("rhc_setting", "unknown setting '" + FLAGS_rhc_setting +
                                          "' (valid: working, paper, cost_to_go)");
    }
    if (FLAGS_rhc_setting != "cost_to_go") {
      for (const char* flag :
           {"rhc_cost_to_go_linear_term", "rhc_cost_to_go_final_posture_fixed",
            "rhc_cost_to_go_ankle_torque_fixed", "rhc_cost_to_go_active_boxes_held",
            "rhc_cost_to_go_stage_gradient", "rhc_cost_to_go_gait_torque_box",
            "rhc_cost_to_go_discounted", "rhc_cost_to_go_second_order",
            "rhc_cost_to_go_gait_fixed_point"}) {
        if (!gflags::GetCommandLineFlagInfoOrDie(flag).is_default) {
          tools::FlagError(flag, "needs --rhc_setting=cost_to_go");
        }
      }
    }
    if (!gflags::GetCommandLineFlagInfoOrDie("rhc_horizon_s").is_default) {
      options.horizon_s = FLAGS_rhc_horizon_s;
    }
    if (!gflags::GetCommandLineFlagInfoOrDie("rhc_endpoint_scale").is_default) {
      options.endpoint_scale = FLAGS_rhc_endpoint_scale;
    }
    std::vector<double> weights;
    std::string why;
    if (!tools::ParseFiniteList(FLAGS_rhc_endpoint_weights, 2 * kNumJoints, &weights, &why)) {
      tools::FlagError("rhc_endpoint_weights", why);
    }
    std::copy(weights.begin(), weights.end(), options.endpoint_weights.begin());
    options.max_iterations = FLAGS_rhc_max_iterations;
    options.vd_mps = gait.vd;  // eq. 16's vd: the speed the reference was optimized for
    if (const std::optional<OptionError> error = options.Validate()) {
      // Every field a flag sets is the flag's name without "rhc_".
      tools::FlagError("rhc_" + error->field, error->message);
    }
    static const BipedModel controller_model;  // Table 1: the controller's model
    auto rhc = std::make_unique<RhcController>(controller_model, gait, options);
    if (!rhc->ok()) tools::FlagError("rhc_setting", rhc->construction_error());
    return rhc;
  }
  tools::FlagError("controller", "unknown controller '" + name + "'");
}

InitialState StartState(const Gait& gait) {
  InitialState start;  // left leg in stance, stance ankle at x = 0
  if (FLAGS_start == "gait") start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  if (FLAGS_start == "state") start.state = StateFromFlags();
  return start;  // "rest": q = 0, qd = 0
}

std::string SummaryJson(const SimulationOptions& options, const SimulationResult& result,
                        const Controller& controller) {
  JsonWriter json;
  json.BeginObject();
  json.Key("controller").Value(controller.name());
  json.Key("gait").Value(FLAGS_gait_library.empty() ? FLAGS_gait : FLAGS_gait_library);
  json.Key("start").Value(FLAGS_start);
  WriteSummaryFields(result, &json);
  json.Key("options").BeginObject();
  json.Key("duration_s").Value(options.duration_s);
  json.Key("control_period_s").Value(options.control_period_s);
  json.Key("integration_step_s").Value(options.integration_step_s);
  json.Key("impulse_ns").Value(options.impulse_ns);
  json.Key("impulse_time_s").Value(options.impulse_time_s);
  json.Key("impulse_duration_s").Value(options.impulse_duration_s);
  json.Key("torso_mass_scale").Value(options.torso_mass_scale);
  json.Key("contact").Value(ContactModelName(options.fall.contact));
  // null: infinite, i.e. the slip checks are off.
  json.Key("friction_mu").Value(options.fall.friction_mu);
  json.Key("min_hip_height_m").Value(options.fall.min_hip_height_m);
  json.Key("joint_limit_margin_rad").Value(options.fall.joint_limit_margin_rad);
  json.EndObject();
  controller.WriteSummaryFields(&json);
  json.EndObject();
  return json.str();
}

int Run() {
  const SimulationOptions options = OptionsFromFlags();
  ValidateFlags(options);
  // With a speed command, the gait of its first piece starts the run and
  // builds the controller, and its last piece's is the Poincare target.
  std::optional<CommandedGaits> commanded;
  if (!FLAGS_gait_library.empty()) {
    const GaitLibrary library = ReadLibrary(FLAGS_gait_library);
    commanded.emplace(library, CommandFromFlags(library));
  }
  const Gait gait = commanded ? commanded->gaits.front() : ReadPeriodicGait(FLAGS_gait);
  std::unique_ptr<Controller> controller =
      MakeController(FLAGS_controller, commanded ? commanded->gaits.front() : gait);
  if (commanded) {
    const SpeedSwitch when =
        ParseChoice("speed_command_switch", FLAGS_speed_command_switch,
                    {SpeedSwitch::kAtImpact, SpeedSwitch::kImmediate}, SpeedSwitchName);
    controller =
        std::make_unique<SpeedCommandController>(std::move(controller), &*commanded, when);
  }
  const InitialState start = StartState(gait);
  const Gait& target = commanded ? commanded->gaits.back() : gait;
  const RobotState gait_post_impact{target.nodes.front().q, target.nodes.front().qd};

  const SimulationResult result = Simulate(options, start, gait_post_impact, controller.get());

  const std::string summary = SummaryJson(options, result, *controller);
  OutputFiles outputs = Outputs();
  if (!FLAGS_out_csv.empty()) outputs.Set("out_csv", FormatTimeSeriesCsv(result));
  if (!FLAGS_summary_json.empty()) outputs.Set("summary_json", summary + "\n");
  std::string error;
  if (!outputs.Commit(&error)) {
    std::cerr << tools::ToolName() << ": " << error << "\n";
    return tools::kExitFailure;
  }
  std::cout << summary << "\n";
  return tools::kExitOk;
}

}  // namespace
}  // namespace biped

int main(int argc, char** argv) {
  biped::tools::InitTool(
      "simulate the biped's hybrid closed loop (eq. 5-6) and write a time series and a "
      "summary\n"
      "  simulate --controller=pd --gait=FILE [--duration_s=6] [--start=gait|rest] "
      "[--impulse_ns=0] [--impulse_time_s=2.21] [--torso_mass_scale=1] "
      "[--control_period_s=0.01] [--out_csv=FILE] [--summary_json=FILE]",
      &argc, &argv);
  return biped::Run();
}
