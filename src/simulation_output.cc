#include "biped/simulation_output.h"

#include <cmath>
#include <limits>

#include "glog/logging.h"

namespace biped {
namespace {

void AppendVector(const Vec5<double>& v, std::string* out) {
  for (int i = 0; i < kNumJoints; ++i) *out += "," + FormatDouble(v(i));
}

}  // namespace

std::vector<std::string> TimeSeriesColumns() {
  std::vector<std::string> names = {"t", "stance"};
  for (const char* stem : {"q", "qd", "u"}) {
    for (int i = 1; i <= kNumJoints; ++i) names.push_back(stem + std::to_string(i));
  }
  for (const char* name : {"hip_x", "hip_x_rel", "hip_vx", "xcop", "fx_ext", "pitch",
                           "pitch_rate", "hip_y", "stance_foot_x", "swing_foot_y", "f1h", "f1v",
                           "steps", "com_x", "com_x_rel", "com_y", "com_vx", "com_vy"}) {
    names.push_back(name);
  }
  return names;
}

std::string FormatTimeSeriesCsv(const SimulationResult& result) {
  std::string out;
  const std::vector<std::string> names = TimeSeriesColumns();
  for (size_t k = 0; k < names.size(); ++k) out += (k ? "," : "") + names[k];
  out += "\n";
  for (const TimeSeriesRow& row : result.rows) {
    out += FormatDouble(row.t);
    out += row.left_leg_in_stance ? ",L" : ",R";
    AppendVector(row.q, &out);
    AppendVector(row.qd, &out);
    AppendVector(row.u, &out);
    for (const double v : {row.hip_x, row.hip_x_rel, row.hip_vx, row.xcop, row.fx_ext, row.pitch,
                           row.pitch_rate, row.hip_y, row.stance_foot_x, row.swing_foot_y,
                           row.f1h, row.f1v}) {
      out += "," + FormatDouble(v);
    }
    out += "," + std::to_string(row.steps);
    for (const double v : {row.com_x, row.com_x_rel, row.com_y, row.com_vx, row.com_vy}) {
      out += "," + FormatDouble(v);
    }
    out += "\n";
  }
  return out;
}

void WriteSummaryFields(const SimulationResult& r, JsonWriter* json) {
  json->Key("fell").Value(r.fell);
  if (r.fell) {
    json->Key("fall_reason").Value(FallReasonName(r.fall_reason));
    json->Key("fall_time").Value(r.fall_time_s);
    json->Key("fall_detail").Value(r.fall_detail);
  } else {
    json->Key("fall_reason").Null();
    json->Key("fall_time").Null();
    json->Key("fall_detail").Null();
  }
  json->Key("steps").Value(r.steps);
  json->Key("duration").Value(r.duration_s);
  json->Key("sum_sq_torque").Value(r.sum_sq_torque);
  json->Key("mean_speed_last_2s").Value(r.mean_speed_last_2s);
  json->Key("max_abs_xcop").Value(r.max_abs_xcop);

  std::vector<double> poincare, times, lengths, impact_ratios, old_foot_vy;
  for (const ImpactRecord& impact : r.impacts) {
    poincare.push_back(impact.poincare_error);
    times.push_back(impact.t);
    lengths.push_back(impact.step_length_m);
    impact_ratios.push_back(std::abs(impact.impulse(0)) / impact.impulse(1));
    old_foot_vy.push_back(impact.old_stance_foot_velocity(1));
  }
  json->Key("poincare_error").Value(poincare);
  const SampleSummary solve = Summarize(r.solve_us);
  json->Key("solve_us").BeginObject();
  json->Key("median").Value(solve.median).Key("p99").Value(solve.p99).Key("max").Value(solve.max);
  json->EndObject();
  json->Key("controller_calls").Value(static_cast<int>(r.solve_us.size()));
  json->Key("impact_times").Value(times);
  json->Key("step_lengths").Value(lengths);
  json->Key("impact_friction_ratios").Value(impact_ratios);
  // The old stance foot's vertical velocity just after each impact (m/s):
  // > 0 is the lift-off the impact map assumes.
  json->Key("impact_old_foot_vy").Value(old_foot_vy);
  // The relabelled state just after each impact, [q1..q5, qd1..qd5] (rad,
  // rad/s): one run from a post-impact state gives the stride map.
  json->Key("post_impact_states").BeginArray();
  for (const ImpactRecord& impact : r.impacts) {
    Eigen::Matrix<double, 10, 1> x;
    x << impact.plus.q, impact.plus.qd;
    json->Value(x);
  }
  json->EndArray();
  // Friction demand |f1h| / f1v of the pinned stance foot (null: never
  // evaluated, e.g. no push).
  auto ratio_or_null = [&](const char* key, double value, bool seen) {
    json->Key(key);
    if (seen) json->Value(value); else json->Null();
  };
  ratio_or_null("max_friction_ratio", r.max_friction_ratio, true);
  ratio_or_null("max_friction_ratio_push", r.max_friction_ratio_push,
                r.min_f1v_push < std::numeric_limits<double>::infinity());
  ratio_or_null("max_friction_ratio_no_push", r.max_friction_ratio_no_push, true);
  ratio_or_null("max_impact_friction_ratio", r.max_impact_friction_ratio, !r.impacts.empty());
  json->Key("min_f1v").Value(r.min_f1v);
  json->Key("min_f1v_push").Value(r.min_f1v_push);
  json->Key("first_pull_time").Value(r.first_pull_time_s);
  json->Key("pull_time").Value(r.pull_time_s);
  json->Key("integration_steps").Value(r.integration_steps);
  json->Key("final_hip_x").Value(r.rows.empty() ? 0.0 : r.rows.back().hip_x);
}

}  // namespace biped
