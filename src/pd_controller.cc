#include "biped/pd_controller.h"

#include <cmath>
#include <utility>

#include "biped/io.h"
#include "glog/logging.h"

namespace biped {

const char* PdRateName(PdRate rate) {
  switch (rate) {
    case PdRate::kSampled: return "sampled";
    case PdRate::kContinuous: return "continuous";
  }
  return "unknown";
}

const char* PdReferenceName(PdReference reference) {
  switch (reference) {
    case PdReference::kTimeSinceImpact: return "time";
    case PdReference::kHipPhase: return "hip_x";
  }
  return "unknown";
}

const char* PdPastEndName(PdPastEnd past_end) {
  switch (past_end) {
    case PdPastEnd::kHold: return "hold";
    case PdPastEnd::kExtrapolate: return "extrapolate";
  }
  return "unknown";
}

std::optional<OptionError> PdOptions::Validate() const {
  for (const auto& [field, gain] : {std::pair<const char*, double>{"kp", kp}, {"kd", kd}}) {
    if (!(std::isfinite(gain) && gain >= 0.0)) {
      return OptionError{field, "must be a finite number >= 0, got " + FormatShort(gain)};
    }
  }
  if (!(ankle_torque_limit_nm >= 0.0)) {
    return OptionError{"ankle_torque_limit_nm",
                       "must be >= 0 N*m (inf: no limit), got " +
                           FormatShort(ankle_torque_limit_nm)};
  }
  if (!(knee_hip_torque_limit_nm > 0.0)) {
    return OptionError{"knee_hip_torque_limit_nm",
                       "must be > 0 N*m (inf: no limit), got " +
                           FormatShort(knee_hip_torque_limit_nm)};
  }
  return std::nullopt;
}

PdController::PdController(const Gait& gait, const PdOptions& options)
    : gait_(&gait), options_(options), reference_(model_, gait) {
  const std::optional<OptionError> invalid = options_.Validate();
  CHECK(!invalid) << invalid->field << ": " << invalid->message;
  u_max_ = Vec5<double>::Constant(options_.knee_hip_torque_limit_nm);
  u_max_(0) = options_.ankle_torque_limit_nm;
  SetEnd(gait);
}

void PdController::SetEnd(const Gait& gait) {
  CHECK_GE(gait.N, 1);
  CHECK_EQ(static_cast<int>(gait.nodes.size()), gait.N + 1);
  const GaitNode& end = gait.nodes.back();
  end_hip_x_ = model_.Position(Point::kHip, end.q)(0);
  end_hip_vx_ = model_.Velocity(Point::kHip, end.q, end.qd)(0);
}

bool PdController::SetReference(const Gait& gait, double /*vd_mps*/) {
  gait_ = &gait;
  reference_ = GaitReference(model_, gait);
  SetEnd(gait);
  return true;
}

double PdController::Phase(const ControllerInput& in) const {
  if (options_.reference == PdReference::kTimeSinceImpact) return in.time_since_impact_s;
  const double hip_x = model_.Position(Point::kHip, in.q)(0);
  // Ahead of the gait's last posture: on at the gait's final hip speed.
  if (options_.past_end == PdPastEnd::kExtrapolate && hip_x > end_hip_x_ && end_hip_vx_ > 0.0) {
    return gait_->T + (hip_x - end_hip_x_) / end_hip_vx_;
  }
  return reference_.NearestTime(hip_x);
}

Vec5<double> PdController::Compute(const ControllerInput& in) {
  const double s = Phase(in);
  const GaitState ref = options_.past_end == PdPastEnd::kExtrapolate
                            ? reference_.StateAt(s)
                            : InterpolateGait(*gait_, s);
  Vec5<double> u = options_.kp * (ref.q - in.q) + options_.kd * (ref.qd - in.qd);
  if (options_.feedforward) u += ref.u;
  const Vec5<double> clipped = u.cwiseMax(-u_max_).cwiseMin(u_max_);
  if (clipped != u) ++saturated_calls_;
  return clipped;
}

void PdController::WriteSummaryFields(JsonWriter* json) const {
  json->Key("pd_kp").Value(options_.kp);
  json->Key("pd_kd").Value(options_.kd);
  json->Key("pd_rate").Value(PdRateName(options_.rate));
  // null: no limit (JSON has no infinity).
  json->Key("pd_ankle_torque_limit_nm").Value(options_.ankle_torque_limit_nm);
  json->Key("pd_knee_hip_torque_limit_nm").Value(options_.knee_hip_torque_limit_nm);
  json->Key("pd_feedforward").Value(options_.feedforward);
  json->Key("pd_reference").Value(PdReferenceName(options_.reference));
  json->Key("pd_past_end").Value(PdPastEndName(options_.past_end));
  json->Key("pd_saturated_calls").Value(saturated_calls_);
}

}  // namespace biped
