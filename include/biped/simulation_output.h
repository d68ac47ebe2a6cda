// The simulator's two files (docs/conventions.md): the time series (CSV, one row
// per controller call plus the final state) and the summary's fields (JSON),
// every number with 17 significant digits (FormatDouble).
#ifndef BIPED_SIMULATION_OUTPUT_H_
#define BIPED_SIMULATION_OUTPUT_H_

#include <string>
#include <vector>

#include "biped/io.h"
#include "biped/simulator.h"

namespace biped {

// The time series' column names, in file order: the contract's
// t,stance,q1..q5,qd1..qd5,u1..u5,hip_x,hip_x_rel,hip_vx,xcop,fx_ext,pitch,
// pitch_rate, then hip_y,stance_foot_x,swing_foot_y,f1h,f1v,steps and the
// centre of mass com_x,com_x_rel,com_y,com_vx,com_vy.
std::vector<std::string> TimeSeriesColumns();
std::string FormatTimeSeriesCsv(const SimulationResult& result);

// Writes the result's summary fields as Key/Value pairs into an open object:
// fell, fall_reason, fall_time, fall_detail, steps, duration, sum_sq_torque,
// mean_speed_last_2s, max_abs_xcop, poincare_error, solve_us, impact_times,
// step_lengths, the friction and contact statistics, final_hip_x.
void WriteSummaryFields(const SimulationResult& result, JsonWriter* json);

}  // namespace biped

#endif  // BIPED_SIMULATION_OUTPUT_H_
