#include "biped/gait_library.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "biped/io.h"
#include "glog/logging.h"

namespace biped {
namespace {

constexpr size_t kMaxIndexBytes = 1 << 20;
constexpr double kSameSpeed_mps = 1e-9;
constexpr double kRelativeTolerance = 1e-6;

bool Differs(double a, double b) {
  return !(std::abs(a - b) <= kRelativeTolerance * std::max(std::abs(a), std::abs(b)));
}

}  // namespace

const char kGaitLibraryIndexHeader[] =
    "vd_mps,T_s,step_length_m,J1,sum_sq_torque_per_step,cot_torque_per_m,cot_mech,file";

bool ReadGaitLibrary(const std::string& dir, GaitLibrary* library, std::string* error) {
  const std::string index = dir + "/index.csv";
  std::string text;
  std::string why;
  if (!ReadRegularFile(index, kMaxIndexBytes, &text, &why)) {
    *error = index + ":0: " + why.substr(index.size() + 2);  // why starts "index: "
    return false;
  }
  GaitLibrary result;
  result.dir = dir;
  std::stringstream lines(text);
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  const auto fail = [&](int at, const std::string& what) {
    *error = index + ":" + std::to_string(at) + ": " + what;
    return false;
  };
  while (std::getline(lines, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!header_seen) {
      if (!line.empty() && line[0] == '#') continue;
      if (line != kGaitLibraryIndexHeader) {
        return fail(line_no, std::string("expected the header '") + kGaitLibraryIndexHeader +
                                 "'");
      }
      header_seen = true;
      continue;
    }
    const std::vector<std::string> fields = SplitCsv(line);
    if (fields.size() != 8) {
      return fail(line_no, "expected 8 fields, got " + std::to_string(fields.size()));
    }
    GaitLibraryEntry entry;
    double numbers[7];
    for (int i = 0; i < 7; ++i) {
      if (!ParseFiniteNumber(fields[i], &numbers[i])) {
        return fail(line_no, "field " + std::to_string(i + 1) + " ('" + fields[i] +
                                 "') is not a finite number");
      }
    }
    entry.vd_mps = numbers[0];
    entry.T_s = numbers[1];
    entry.file = fields[7];
    if (!(entry.vd_mps > 0.0)) return fail(line_no, "vd_mps must be > 0");
    if (!(entry.T_s > 0.0)) return fail(line_no, "T_s must be > 0");
    if (entry.file.empty()) return fail(line_no, "empty file name");
    if (!result.gaits.empty() && !(entry.vd_mps > result.gaits.back().vd_mps)) {
      return fail(line_no, "vd_mps " + FormatShort(entry.vd_mps) +
                               " not above the previous row's " +
                               FormatShort(result.gaits.back().vd_mps) +
                               " (rows must be sorted by vd_mps, strictly ascending)");
    }
    const std::string path = dir + "/" + entry.file;
    if (!ReadGaitFile(path, &entry.gait, &why)) {
      *error = why;
      return false;
    }
    if (Differs(entry.gait.vd, entry.vd_mps)) {
      return fail(line_no, "vd_mps " + FormatShort(entry.vd_mps) + " but " + path +
                               " has vd=" + FormatShort(entry.gait.vd));
    }
    if (Differs(entry.gait.T, entry.T_s)) {
      return fail(line_no, "T_s " + FormatShort(entry.T_s) + " but " + path + " has T=" +
                               FormatShort(entry.gait.T));
    }
    if (!result.gaits.empty() && entry.gait.N != result.gaits.front().gait.N) {
      return fail(line_no, path + " has N=" + std::to_string(entry.gait.N) +
                               ", the first gait N=" +
                               std::to_string(result.gaits.front().gait.N) +
                               " (all gaits need the same N)");
    }
    result.gaits.push_back(std::move(entry));
  }
  if (!header_seen) return fail(line_no, "no header row");
  if (result.gaits.empty()) return fail(line_no, "no gait rows");
  *library = std::move(result);
  return true;
}

Gait BlendGaits(const Gait& a, const Gait& b, double w) {
  CHECK_EQ(a.N, b.N);
  CHECK(w >= 0.0 && w <= 1.0) << w;
  Gait g;
  g.N = a.N;
  g.T = (1.0 - w) * a.T + w * b.T;
  g.vd = (1.0 - w) * a.vd + w * b.vd;
  g.cost = (1.0 - w) * a.cost + w * b.cost;
  g.SetHeader("T", FormatDouble(g.T));
  g.SetHeader("N", std::to_string(g.N));
  g.SetHeader("vd", FormatDouble(g.vd));
  g.SetHeader("cost", FormatDouble(g.cost));
  g.nodes.resize(a.N + 1);
  for (int k = 0; k <= a.N; ++k) {
    const GaitNode& na = a.nodes[k];
    const GaitNode& nb = b.nodes[k];
    GaitNode& n = g.nodes[k];
    n.t = g.T * k / g.N;
    n.q = (1.0 - w) * na.q + w * nb.q;
    n.qd = (1.0 - w) * na.qd + w * nb.qd;
    n.qdd = (1.0 - w) * na.qdd + w * nb.qdd;
    n.u = (1.0 - w) * na.u + w * nb.u;
  }
  return g;
}

Gait GaitForSpeed(const GaitLibrary& library, double v) {
  CHECK(!library.gaits.empty());
  CHECK(v >= library.min_vd() - kSameSpeed_mps && v <= library.max_vd() + kSameSpeed_mps)
      << v;
  for (const GaitLibraryEntry& e : library.gaits) {
    if (std::abs(e.vd_mps - v) <= kSameSpeed_mps) return e.gait;
  }
  // The first speed above v, and the one below it.
  const auto above = std::find_if(library.gaits.begin(), library.gaits.end(),
                                  [v](const GaitLibraryEntry& e) { return e.vd_mps > v; });
  CHECK(above != library.gaits.begin() && above != library.gaits.end());
  const auto below = above - 1;
  const double w = (v - below->vd_mps) / (above->vd_mps - below->vd_mps);
  return BlendGaits(below->gait, above->gait, w);
}

int SpeedCommand::PieceAt(double t) const {
  const auto after = std::upper_bound(t_s.begin(), t_s.end(), t);
  return std::max(0, static_cast<int>(after - t_s.begin()) - 1);
}

bool ParseSpeedCommand(const std::string& text, SpeedCommand* command, std::string* why) {
  SpeedCommand result;
  if (text.empty()) {
    *why = "empty (expected t0:v0,t1:v1,... with t0 = 0)";
    return false;
  }
  const std::vector<std::string> pieces = SplitCsv(text);
  for (size_t i = 0; i < pieces.size(); ++i) {
    const std::string& piece = pieces[i];
    const size_t colon = piece.find(':');
    double t = 0.0, v = 0.0;
    if (colon == std::string::npos || !ParseFiniteNumber(piece.substr(0, colon), &t) ||
        !ParseFiniteNumber(piece.substr(colon + 1), &v)) {
      *why = "piece " + std::to_string(i + 1) + " ('" + piece +
             "') is not t:v with two finite numbers";
      return false;
    }
    if (i == 0 && t != 0.0) {
      *why = "the first time must be 0, got " + FormatShort(t);
      return false;
    }
    if (i > 0 && !(t > result.t_s.back())) {
      *why = "times must be strictly increasing: " + FormatShort(t) + " after " +
             FormatShort(result.t_s.back());
      return false;
    }
    if (!(v > 0.0)) {
      *why = "speed " + FormatShort(v) + " at t=" + FormatShort(t) + " must be > 0";
      return false;
    }
    result.t_s.push_back(t);
    result.v_mps.push_back(v);
  }
  *command = std::move(result);
  return true;
}

CommandedGaits::CommandedGaits(const GaitLibrary& library, const SpeedCommand& c)
    : command(c) {
  for (const double v : command.v_mps) gaits.push_back(GaitForSpeed(library, v));
}

const char* SpeedSwitchName(SpeedSwitch when) {
  switch (when) {
    case SpeedSwitch::kAtImpact: return "impact";
    case SpeedSwitch::kImmediate: return "immediate";
  }
  return "unknown";
}

SpeedCommandController::SpeedCommandController(std::unique_ptr<Controller> inner,
                                               const CommandedGaits* gaits, SpeedSwitch when)
    : inner_(std::move(inner)), gaits_(gaits), when_(when) {
  CHECK(inner_ != nullptr);
  CHECK(!gaits_->gaits.empty());
}

Vec5<double> SpeedCommandController::Compute(const ControllerInput& in) {
  const int piece = gaits_->command.PieceAt(in.t);
  // The first call after an impact has the new step count.
  const bool now = when_ == SpeedSwitch::kImmediate || in.steps != last_steps_;
  last_steps_ = in.steps;
  if (piece != piece_ && now) {
    CHECK(inner_->SetReference(gaits_->gaits[piece], gaits_->command.v_mps[piece]))
        << inner_->name() << " cannot change its reference";
    piece_ = piece;
    ++switches_;
    switch_times_.push_back(in.t);
  }
  return inner_->Compute(in);
}

void SpeedCommandController::WriteSummaryFields(JsonWriter* json) const {
  inner_->WriteSummaryFields(json);
  json->Key("speed_command").BeginArray();
  for (size_t i = 0; i < gaits_->command.t_s.size(); ++i) {
    json->BeginArray().Value(gaits_->command.t_s[i]).Value(gaits_->command.v_mps[i]).EndArray();
  }
  json->EndArray();
  json->Key("speed_command_switch").Value(SpeedSwitchName(when_));
  json->Key("speed_command_switches").Value(switches_);
  json->Key("speed_command_switch_times").Value(switch_times_);
}

}  // namespace biped
