// optimize_gait: finds the symmetric, periodic, low-torque walking gait of the
// paper's §3.1 (eq. 11-26) with Ceres, and writes it as a gait file.
//
//   optimize_gait --flagfile=data/paper_gait.flags --out=data/gait_vd0.5.csv
//   optimize_gait --vd=0.5 --out=gait.csv --full_report
//
// Prints every continuation stage (penalty weights, violations, J1 and Ceres'
// BriefReport), then the final constraint violations, the physical checks, T,
// step length, mean speed, J1 and the wall time.  Exits 1 (with the
// violations) if the tolerances are not met, 2 on a bad flag.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "biped/gait_problem.h"
#include "biped/io.h"
#include "biped/model.h"
#include "gflags/gflags.h"
#include "gait_flags.h"
#include "tool_common.h"

DEFINE_int32(coarse_start_N, 0,
             "if > 0, start from the solution of the same problem on this coarser grid (even, "
             ">= 4, < N), interpolated; 0: from the plain interpolation");
DEFINE_string(init_gait, "",
              "if set, start from this gait file (docs/conventions.md; a neighbouring "
              "speed's solution, say), interpolated at equal phase onto this grid; "
              "excludes --coarse_start_N");
DEFINE_string(init_gait_duration, "scaled",
              "T of the --init_gait start: 'gait' (the file's T) or 'scaled' (the file's T "
              "times its vd / --vd)");
DEFINE_int32(perturb_seed, -1,
             "if >= 0, perturb the interpolated initial guess with this random seed");
DEFINE_double(perturb_q_rad, 0.05, "perturbation of every q(j) (uniform, +- rad), in [0, 1]");
DEFINE_double(perturb_u_nm, 10.0, "perturbation of every u(j) (uniform, +- N*m), in [0, 500]");
DEFINE_double(perturb_t_fraction, 0.1, "perturbation of T (uniform, +- fraction), in [0, 0.9]");

// Output.
DEFINE_string(out, "", "gait file to write (docs/conventions.md); empty: write nothing");
DEFINE_bool(full_report, false, "print Ceres' FullReport of the last stage");
DEFINE_bool(progress, false, "print Ceres' per-iteration table of every stage");

namespace biped {
namespace {

// The swing foot's lowest point between the nodes is reported at this
// resolution (README, "The experiments' gait").
constexpr double kInterpolantResolution_s = 1e-3;

void PrintViolations(const ConstraintViolations& v, const GaitProblemOptions& o) {
  std::printf("constraint violations (tolerance):\n");
  std::printf("  dynamics eq. 18       %.3e N*m (%.0e)\n", v.dynamics_nm(),
              o.dynamics_tolerance_nm);
  std::printf("  periodicity eq. 21    %.3e rad/s (%.0e)\n", v.periodicity(),
              o.periodicity_tolerance);
  std::printf("  final posture eq. 20  %.3e rad (%.0e)\n", v.final_posture,
              o.periodicity_tolerance);
  std::printf("  joint rates eq. 22    %.3e rad/s (%.0e)\n", v.joint_rate_radps(),
              o.inequality_tolerance);
  std::printf("  clearance eq. 24      %.3e m (%.0e)\n", v.clearance_m, o.inequality_tolerance);
  std::printf("  swing foot height     %.3e m (%.0e)\n", v.foot_height_m(),
              o.inequality_tolerance);
  std::printf("  q box, u box          %.3e rad, %.3e N*m (%.0e)\n", v.q_box(), v.u_box,
              o.inequality_tolerance);
}

int Run() {
  const BipedModel model;
  GaitProblemOptions options = tools::GaitOptionsFromFlags(model);
  options.log_iterations = FLAGS_progress;
  OutputFiles outputs;  // checked before the optimization, written after it
  outputs.Add("out", FLAGS_out);
  tools::CheckOutputs(outputs);
  GuessPerturbation perturbation;
  perturbation.seed = static_cast<unsigned>(FLAGS_perturb_seed);
  perturbation.q_rad = FLAGS_perturb_q_rad;
  perturbation.u_nm = FLAGS_perturb_u_nm;
  perturbation.t_fraction = FLAGS_perturb_t_fraction;
  if (const std::optional<OptionError> error = perturbation.Validate()) {
    tools::FlagError(tools::FlagOfGaitField(error->field), error->message);
  }
  if (FLAGS_coarse_start_N != 0 &&
      (FLAGS_coarse_start_N < 4 || FLAGS_coarse_start_N % 2 != 0 ||
       FLAGS_coarse_start_N >= options.num_intervals)) {
    tools::FlagError("coarse_start_N", "must be 0 or even, >= 4 and below --N = " +
                                           std::to_string(options.num_intervals) + ", got " +
                                           std::to_string(FLAGS_coarse_start_N));
  }
  if (FLAGS_init_gait_duration != "gait" && FLAGS_init_gait_duration != "scaled") {
    tools::FlagError("init_gait_duration",
                     "must be 'gait' or 'scaled', got '" + FLAGS_init_gait_duration + "'");
  }
  std::optional<Gait> init_gait;
  if (!FLAGS_init_gait.empty()) {
    if (FLAGS_coarse_start_N != 0) {
      tools::FlagError("init_gait", "excludes --coarse_start_N");
    }
    Gait gait;
    std::string error;
    if (!ReadGaitFile(FLAGS_init_gait, &gait, &error)) tools::FlagError("init_gait", error);
    if (!(gait.vd > 0.0)) {
      tools::FlagError("init_gait", FLAGS_init_gait + ": vd must be > 0 to scale T, got " +
                                        FormatDouble(gait.vd));
    }
    init_gait = gait;
  }
  GaitProblem problem(model, options);
  if (init_gait) {
    const double scale = FLAGS_init_gait_duration == "scaled" ? init_gait->vd / options.vd_mps
                                                              : 1.0;
    problem.InitializeFromGait(*init_gait, init_gait->T * scale);
    std::printf("start from %s (vd = %.17g m/s, T = %.17g s, N = %d): T = %.17g s\n",
                FLAGS_init_gait.c_str(), init_gait->vd, init_gait->T, init_gait->N,
                problem.duration_s());
  }
  if (FLAGS_coarse_start_N > 0) {
    GaitProblemOptions coarse_options = options;
    coarse_options.num_intervals = FLAGS_coarse_start_N;
    GaitProblem coarse(model, coarse_options);
    const GaitSolveResult coarse_result = coarse.Solve();
    std::printf("coarse start: N = %d, %s, J1 = %.10f, stages = %zu, iterations = %d, "
                "wall time = %.4f s\n",
                FLAGS_coarse_start_N, coarse_result.converged ? "converged" : "NOT converged",
                coarse.CostJ1(), coarse_result.stages.size(), coarse_result.total_iterations,
                coarse_result.wall_time_s);
    problem.InitializeFromGait(coarse.ToGait());
  }
  if (FLAGS_perturb_seed >= 0) {
    problem.PerturbGuess(perturbation);
  }
  std::printf("initial guess: T = %.6f s, J1 = %.6f\n", problem.duration_s(), problem.CostJ1());
  const GaitSolveResult result = problem.Solve([](const StageReport& stage) {
    std::printf("%s\n    %s\n", FormatStage(stage).c_str(),
                stage.summary.BriefReport().c_str());
    std::fflush(stdout);
  });
  if (FLAGS_full_report && !result.stages.empty()) {
    std::printf("%s\n", result.stages.back().summary.FullReport().c_str());
  }

  const ConstraintViolations v = problem.Violations();
  PrintViolations(v, options);
  const PhysicalValidity pv = problem.Validity();
  std::printf("physical validity:\n");
  std::printf("  min stance f1v          %.3f N (> 0 needed)\n", pv.min_normal_force_n);
  std::printf("  max stance |f1h|/f1v    %.4f\n", pv.max_friction_ratio);
  std::printf("  impact impulse          (%.4f, %.4f) N*s (vertical > 0 needed)\n",
              pv.impact_impulse_ns(0), pv.impact_impulse_ns(1));
  std::printf("  impact |Ix|/Iy          %.4f\n", pv.impact_friction_ratio);
  std::printf("  old stance foot after   (%.4f, %.4f) m/s (upward needed)\n",
              pv.old_stance_foot_velocity_mps(0), pv.old_stance_foot_velocity_mps(1));
  const Gait solved = problem.ToGait();
  const LowestSwingFootBetweenNodes between =
      FindLowestSwingFootOnInterpolant(model, solved, kInterpolantResolution_s);
  const double touchdown_vy = TouchdownVerticalVelocity(model, solved);
  std::printf("swing foot:\n");
  std::printf("  lowest on the interpolant (1 ms)  %.3e m at t = %.3f s\n", between.height_m,
              between.t_s);
  std::printf("  vertical velocity at touchdown    %.4f m/s\n", touchdown_vy);
  const double step = problem.StepLength();
  std::printf("T = %.17g s\nstep length = %.17g m\nmean speed = %.17g m/s\nJ1 = %.17g\n",
              problem.duration_s(), step, step / problem.duration_s(), problem.CostJ1());
  std::printf("stages = %zu, iterations = %d, wall time = %.4f s\n", result.stages.size(),
              result.total_iterations, result.wall_time_s);

  if (!result.converged || !pv.Holds()) {
    std::fprintf(stderr, "%s: %s\n", tools::ToolName().c_str(),
                 !result.converged ? "tolerances not met (violations above); no gait written"
                                   : "the gait breaks a contact assumption; no gait written");
    return tools::kExitFailure;
  }
  if (!FLAGS_out.empty()) {
    Gait gait = solved;
    gait.SetHeader("step_length", FormatDouble(step));
    gait.SetHeader("mean_speed", FormatDouble(step / problem.duration_s()));
    gait.SetHeader("wu", FormatDouble(options.wu));
    gait.SetHeader("wv", FormatDouble(options.wv));
    gait.SetHeader("wr", FormatDouble(options.wr));
    gait.SetHeader("epsilon", FormatDouble(options.epsilon));
    gait.SetHeader("clearance_m", FormatDouble(options.clearance_m));
    if (options.clearance_on_interpolant) {
      gait.SetHeader("clearance_on_interpolant", "1");
      gait.SetHeader("landing_height_m", FormatDouble(options.landing_height_m));
      gait.SetHeader("landing_slope_mps", FormatDouble(options.landing_slope_mps));
    }
    if (options.touchdown_speed_mps > 0.0) {
      gait.SetHeader("touchdown_speed_mps", FormatDouble(options.touchdown_speed_mps));
    }
    if (options.min_normal_force_n > 0.0) {
      gait.SetHeader("min_normal_force_n", FormatDouble(options.min_normal_force_n));
    }
    gait.SetHeader("dynamics_defect_nm", FormatDouble(v.dynamics_nm()));
    gait.SetHeader("periodicity_error", FormatDouble(v.periodicity()));
    const LowestSwingFoot lowest = FindLowestSwingFoot(model, gait);
    gait.SetHeader("min_swing_foot_height_m", FormatDouble(lowest.height_m));
    gait.SetHeader("min_swing_foot_node", std::to_string(lowest.node));
    gait.SetHeader("min_swing_foot_interpolant_m", FormatDouble(between.height_m));
    gait.SetHeader("touchdown_vy_mps", FormatDouble(touchdown_vy));
    outputs.Set("out", FormatGait(gait));
    std::string error;
    if (!outputs.Commit(&error)) {
      std::fprintf(stderr, "%s: --out: %s\n", tools::ToolName().c_str(), error.c_str());
      return tools::kExitFailure;
    }
    std::printf("wrote %s\n", FLAGS_out.c_str());
  }
  return tools::kExitOk;
}

}  // namespace
}  // namespace biped

int main(int argc, char** argv) {
  biped::tools::InitTool(
      "optimize the paper's periodic walking gait (eq. 11-26) and write a gait file\n"
      "  optimize_gait --flagfile=data/paper_gait.flags --out=gait.csv",
      &argc, &argv);
  return biped::Run();
}
