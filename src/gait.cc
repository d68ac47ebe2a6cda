#include "biped/gait.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <sstream>
#include <tuple>

#include "biped/io.h"
#include "glog/logging.h"

namespace biped {
namespace {

constexpr const char* kRequiredKeys[] = {"T", "N", "vd", "cost"};

// What a gait file may hold (docs/conventions.md), each bound far beyond any
// gait of this robot and far inside what the model evaluates finitely:
constexpr size_t kMaxFileBytes = 10 << 20;  // N = 2000 takes ~1 MB
constexpr int kMaxIntervals = 2000;         // GaitProblemOptions' bound
constexpr double kMaxDuration_s = 100.0;    // ditto
constexpr double kMaxAngle_rad = 2.0 * M_PI;
constexpr double kMaxRate_radps = 1e3;
constexpr double kMaxAcceleration_radps2 = 1e6;
constexpr double kMaxTorque_nm = 1e5;

// Column names of the node rows: t, then q, qd, qdd and u, five each.
std::vector<std::string> ColumnNames() {
  std::vector<std::string> names = {"t"};
  for (const char* stem : {"q", "qd", "qdd", "u"}) {
    for (int i = 1; i <= kNumJoints; ++i) names.push_back(stem + std::to_string(i));
  }
  return names;
}

Vec5<double> Hermite(double s, double h, const Vec5<double>& p0, const Vec5<double>& m0,
                     const Vec5<double>& p1, const Vec5<double>& m1) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * m0 + (-2 * s3 + 3 * s2) * p1 +
         (s3 - s2) * h * m1;
}

}  // namespace

void Gait::SetHeader(const std::string& key, const std::string& value) {
  for (auto& entry : header) {
    if (entry.first == key) {
      entry.second = value;
      return;
    }
  }
  header.emplace_back(key, value);
}

GaitState InterpolateGait(const Gait& gait, double t) {
  CHECK_GE(gait.N, 1);
  CHECK_EQ(static_cast<int>(gait.nodes.size()), gait.N + 1);
  const double dt = gait.T / gait.N;
  const double clamped = std::min(std::max(t, 0.0), gait.T);
  const int j = std::min(static_cast<int>(clamped / dt), gait.N - 1);
  const double s = (clamped - j * dt) / dt;
  const GaitNode& a = gait.nodes[j];
  const GaitNode& b = gait.nodes[j + 1];
  GaitState state;
  state.q = Hermite(s, dt, a.q, a.qd, b.q, b.qd);
  state.qd = Hermite(s, dt, a.qd, a.qdd, b.qd, b.qdd);
  state.u = (1 - s) * a.u + s * b.u;
  return state;
}

bool ParseGait(const std::string& text, const std::string& name, Gait* gait,
               std::string* error) {
  *gait = Gait();
  std::stringstream stream(text);
  std::string line;
  int line_number = 0;
  auto fail = [&](const std::string& what) {
    *error = name + ":" + std::to_string(line_number) + ": " + what;
    return false;
  };

  // Header: "# key=value" lines.
  std::map<std::string, double> values;
  bool have_columns = false;
  std::vector<int> column_of;  // index in ColumnNames() -> index in the row
  size_t row_width = 0;
  const std::vector<std::string> names = ColumnNames();
  while (std::getline(stream, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (have_columns) return fail("header line after the column names");
      const size_t key_start = line.find_first_not_of("# ");
      const std::string body = key_start == std::string::npos ? "" : line.substr(key_start);
      const size_t eq = body.find('=');
      if (eq == std::string::npos || eq == 0) return fail("expected '# key=value'");
      const std::string key = body.substr(0, eq), value = body.substr(eq + 1);
      gait->header.emplace_back(key, value);
      double number;
      if (ParseFiniteNumber(value, &number)) values[key] = number;
      continue;
    }
    if (!have_columns) {
      for (const char* key : kRequiredKeys) {
        if (!values.count(key)) {
          return fail(std::string("missing or non-numeric header '# ") + key + "=...'");
        }
      }
      gait->T = values["T"];
      gait->vd = values["vd"];
      gait->cost = values["cost"];
      const double n = values["N"];
      if (!(gait->T > 0 && gait->T <= kMaxDuration_s)) {
        return fail("T must be in (0, " + FormatShort(kMaxDuration_s) + "] s");
      }
      if (n != std::floor(n) || n < 2 || n > kMaxIntervals) {
        return fail("N must be an integer in [2, " + std::to_string(kMaxIntervals) + "]");
      }
      gait->N = static_cast<int>(n);
      const std::vector<std::string> header = SplitCsv(line);
      row_width = header.size();
      column_of.assign(names.size(), -1);
      for (size_t c = 0; c < header.size(); ++c) {
        if (std::find(header.begin(), header.begin() + c, header[c]) != header.begin() + c) {
          return fail("column '" + header[c] + "' appears twice");
        }
        const auto it = std::find(names.begin(), names.end(), header[c]);
        if (it != names.end()) column_of[it - names.begin()] = static_cast<int>(c);
      }
      for (size_t k = 0; k < names.size(); ++k) {
        if (column_of[k] < 0) return fail("missing column '" + names[k] + "'");
      }
      have_columns = true;
      continue;
    }
    const std::vector<std::string> fields = SplitCsv(line);
    if (fields.size() != row_width) {
      return fail("expected " + std::to_string(row_width) + " fields, got " +
                  std::to_string(fields.size()));
    }
    std::vector<double> row(names.size());
    for (size_t k = 0; k < names.size(); ++k) {
      const std::string& field = fields[column_of[k]];
      if (field.find('\0') != std::string::npos) {
        return fail("column '" + names[k] + "': a NUL byte inside the number");
      }
      if (!ParseFiniteNumber(field, &row[k])) {
        return fail("column '" + names[k] + "': '" + field + "' is not a finite number");
      }
    }
    if (static_cast<int>(gait->nodes.size()) > gait->N) {
      return fail("more than N + 1 = " + std::to_string(gait->N + 1) + " rows");
    }
    GaitNode node;
    node.t = row[0];
    for (int i = 0; i < kNumJoints; ++i) {
      node.q(i) = row[1 + i];
      node.qd(i) = row[6 + i];
      node.qdd(i) = row[11 + i];
      node.u(i) = row[16 + i];
    }
    for (const auto& [stem, values, bound, unit] :
         {std::tuple<const char*, const Vec5<double>*, double, const char*>{
              "q", &node.q, kMaxAngle_rad, "rad"},
          {"qd", &node.qd, kMaxRate_radps, "rad/s"},
          {"qdd", &node.qdd, kMaxAcceleration_radps2, "rad/s^2"},
          {"u", &node.u, kMaxTorque_nm, "N*m"}}) {
      for (int i = 0; i < kNumJoints; ++i) {
        if (std::abs((*values)(i)) > bound) {
          return fail("column '" + std::string(stem) + std::to_string(i + 1) + "': " +
                      FormatShort((*values)(i)) + " is beyond +-" + FormatShort(bound) + " " +
                      unit);
        }
      }
    }
    const int j = static_cast<int>(gait->nodes.size());
    const double expected_t = j * gait->T / gait->N;
    if (std::abs(node.t - expected_t) > 1e-9 * std::max(1.0, gait->T)) {
      return fail("t = " + FormatDouble(node.t) + " but row " + std::to_string(j) +
                  " should be at j T / N = " + FormatDouble(expected_t));
    }
    gait->nodes.push_back(node);
  }
  if (!have_columns) return fail("no column header row");
  if (static_cast<int>(gait->nodes.size()) != gait->N + 1) {
    return fail("expected N + 1 = " + std::to_string(gait->N + 1) + " rows, got " +
                std::to_string(gait->nodes.size()));
  }
  return true;
}

bool ReadGaitFile(const std::string& path, Gait* gait, std::string* error) {
  std::string text;
  if (!ReadRegularFile(path, kMaxFileBytes, &text, error)) {
    *error = path + ":0: " + error->substr(path.size() + 2);
    return false;
  }
  return ParseGait(text, path, gait, error);
}

std::string FormatGait(const Gait& gait) {
  // T, N, vd and cost first, from the fields; then any other header entries.
  std::string out = "# T=" + FormatDouble(gait.T) + "\n# N=" + std::to_string(gait.N) +
                    "\n# vd=" + FormatDouble(gait.vd) + "\n# cost=" + FormatDouble(gait.cost) +
                    "\n";
  for (const auto& [key, value] : gait.header) {
    if (std::find(std::begin(kRequiredKeys), std::end(kRequiredKeys), key) ==
        std::end(kRequiredKeys)) {
      out += "# " + key + "=" + value + "\n";
    }
  }
  const std::vector<std::string> names = ColumnNames();
  for (size_t k = 0; k < names.size(); ++k) out += (k ? "," : "") + names[k];
  out += "\n";
  for (const GaitNode& node : gait.nodes) {
    out += FormatDouble(node.t);
    for (const Vec5<double>* v : {&node.q, &node.qd, &node.qdd, &node.u}) {
      for (int i = 0; i < kNumJoints; ++i) out += "," + FormatDouble((*v)(i));
    }
    out += "\n";
  }
  return out;
}

bool WriteGaitFile(const std::string& path, const Gait& gait, std::string* error) {
  return WriteFileAtomically(path, FormatGait(gait), error);
}

LowestSwingFoot FindLowestSwingFoot(const BipedModel& model, const Gait& gait) {
  CHECK_GE(gait.N, 2);
  LowestSwingFoot lowest;
  lowest.height_m = std::numeric_limits<double>::infinity();
  for (int j = 1; j < gait.N; ++j) {
    const double height = model.Position(Point::kSwingFoot, gait.nodes[j].q)(1);
    if (height < lowest.height_m) lowest = {height, j};
  }
  return lowest;
}

LowestSwingFootBetweenNodes FindLowestSwingFootOnInterpolant(const BipedModel& model,
                                                             const Gait& gait,
                                                             double resolution_s) {
  CHECK_GT(resolution_s, 0.0);
  LowestSwingFootBetweenNodes lowest;
  lowest.height_m = std::numeric_limits<double>::infinity();
  for (int k = 1; k * resolution_s < gait.T; ++k) {
    const double t = k * resolution_s;
    const double height = model.Position(Point::kSwingFoot, InterpolateGait(gait, t).q)(1);
    if (height < lowest.height_m) lowest = {height, t};
  }
  return lowest;
}

double TouchdownVerticalVelocity(const BipedModel& model, const Gait& gait) {
  const GaitNode& last = gait.nodes.back();
  return model.Velocity(Point::kSwingFoot, last.q, last.qd)(1);
}

double GaitPeriodicityError(const BipedModel& model, const Gait& gait) {
  const GaitNode& first = gait.nodes.front();
  const GaitNode& last = gait.nodes.back();
  const ImpactResult<double> impact = model.Impact(last.q, last.qd);
  return std::max((first.q - impact.q_plus).cwiseAbs().maxCoeff(),
                  (first.qd - impact.qd_plus).cwiseAbs().maxCoeff());
}

}  // namespace biped
