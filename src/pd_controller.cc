#include "biped/pd_controller.h"

#include <cmath>
#include <utility>

#include "biped/io.h"
#include "glog/logging.h"

namespace biped {

std::optional<OptionError> PdGains::Validate() const {
  for (const auto& [field, gain] : {std::pair<const char*, double>{"kp", kp}, {"kd", kd}}) {
    if (!(std::isfinite(gain) && gain >= 0.0)) {
      return OptionError{field, "must be a finite number >= 0, got " + FormatShort(gain)};
    }
  }
  return std::nullopt;
}

PdController::PdController(const Gait& gait, const PdGains& gains,
                           const TorqueBounds& limits)
    : gait_(gait), gains_(gains), limits_(limits) {
  const std::optional<OptionError> invalid = gains_.Validate();
  CHECK(!invalid) << invalid->field << ": " << invalid->message;
  CHECK_GE(gait_.N, 1);
  CHECK_EQ(static_cast<int>(gait_.nodes.size()), gait_.N + 1);
  CHECK((limits_.u_min.array() <= limits_.u_max.array()).all());
}

Vec5<double> PdController::Compute(const ControllerInput& in) {
  // The reference is the gait at the time since the last impact; past T it
  // stays at the gait's final state (see the header).
  const GaitState ref = InterpolateGait(gait_, in.time_since_impact_s);
  Vec5<double> u = gains_.kp * (ref.q - in.q) + gains_.kd * (ref.qd - in.qd);
  if (gains_.feedforward) u += ref.u;
  const Vec5<double> clipped = u.cwiseMax(limits_.u_min).cwiseMin(limits_.u_max);
  if (clipped != u) ++saturated_calls_;
  return clipped;
}

void PdController::WriteSummaryFields(JsonWriter* json) const {
  json->Key("pd_kp").Value(gains_.kp);
  json->Key("pd_kd").Value(gains_.kd);
  json->Key("pd_feedforward").Value(gains_.feedforward);
  json->Key("pd_saturated_calls").Value(saturated_calls_);
}

}  // namespace biped
