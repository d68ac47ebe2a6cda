// The simulate tool's command-line contract (docs/conventions.md): flags and
// defaults, the time series and the summary, and what bad input gets.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "biped/gait.h"
#include "biped/io.h"
#include "biped/pd_controller.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "test_gait.h"
#include "tool_runner.h"

namespace biped {
namespace {

using nlohmann::json;
using testing::RunTool;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/simulate_tool_test_" + std::to_string(::getpid()) + "_" + name;
}

std::vector<std::string> Split(const std::string& line, char separator) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  std::string field;
  while (std::getline(stream, field, separator)) fields.push_back(field);
  return fields;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int Column(const std::string& name) const {
    for (size_t c = 0; c < header.size(); ++c) {
      if (header[c] == name) return static_cast<int>(c);
    }
    return -1;
  }
  double Number(size_t row, const std::string& name) const {
    return std::strtod(rows.at(row).at(Column(name)).c_str(), nullptr);
  }
};

Csv ParseCsv(const std::string& text) {
  Csv csv;
  std::stringstream stream(text);
  std::string line;
  std::getline(stream, line);
  csv.header = Split(line, ',');
  while (std::getline(stream, line)) csv.rows.push_back(Split(line, ','));
  return csv;
}

class SimulateToolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    gait_path_ = TempPath("gait.csv");
    csv_path_ = TempPath("run.csv");
    json_path_ = TempPath("run.json");
    std::string error;
    ASSERT_TRUE(WriteGaitFile(gait_path_, testing::MakeTestGait(), &error)) << error;
  }
  void TearDown() override {
    for (const std::string& path : {gait_path_, csv_path_, json_path_}) std::remove(path.c_str());
  }
  std::string Outputs() const {
    return " --out_csv=" + csv_path_ + " --summary_json=" + json_path_;
  }
  std::string gait_path_, csv_path_, json_path_;
};

TEST_F(SimulateToolTest, WritesTheTimeSeriesAndTheSummary) {
  // Sampled: the torque is held between rows (checked below).
  const auto r = RunTool("simulate", "--controller=pd --pd_rate=sampled --duration_s=2 --gait=" +
                                         gait_path_ + Outputs());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The summary file is what stdout says.
  const std::string summary_text = testing::ReadFile(json_path_);
  EXPECT_EQ(summary_text, r.out);
  const json summary = json::parse(summary_text);
  EXPECT_FALSE(summary.at("fell").get<bool>());
  EXPECT_TRUE(summary.at("fall_reason").is_null());
  EXPECT_TRUE(summary.at("fall_time").is_null());
  EXPECT_EQ(summary.at("duration").get<double>(), 2.0);
  const int steps = summary.at("steps").get<int>();
  EXPECT_GE(steps, 2);
  EXPECT_EQ(summary.at("poincare_error").size(), static_cast<size_t>(steps));
  for (const char* key : {"median", "p99", "max"}) {
    EXPECT_TRUE(summary.at("solve_us").at(key).is_number()) << key;
  }
  for (const char* key : {"mean_speed_last_2s", "max_abs_xcop", "max_friction_ratio"}) {
    EXPECT_TRUE(summary.at(key).is_number()) << key;
  }
  EXPECT_EQ(summary.at("controller").get<std::string>(), "pd");

  const Csv csv = ParseCsv(testing::ReadFile(csv_path_));
  const std::vector<std::string> required = {
      "t",     "stance", "q1",  "q2",  "q3",  "q4",  "q5",     "qd1",       "qd2",
      "qd3",   "qd4",    "qd5", "u1",  "u2",  "u3",  "u4",     "u5",        "hip_x",
      "hip_x_rel", "hip_vx", "xcop", "fx_ext", "pitch", "pitch_rate"};
  for (size_t c = 0; c < required.size(); ++c) EXPECT_EQ(csv.header.at(c), required[c]);
  // 200 grid calls (t < 2), one per impact, the final state.
  ASSERT_EQ(csv.rows.size(), 200u + steps + 1);
  for (const auto& row : csv.rows) ASSERT_EQ(row.size(), csv.header.size());
  // sum_sq_torque is the integral of the held torque, recomputed here.
  double integral = 0.0;
  for (size_t i = 0; i + 1 < csv.rows.size(); ++i) {
    double uu = 0.0;
    for (int k = 1; k <= 5; ++k) uu += std::pow(csv.Number(i, "u" + std::to_string(k)), 2);
    integral += uu * (csv.Number(i + 1, "t") - csv.Number(i, "t"));
  }
  EXPECT_GT(integral, 100.0);
  EXPECT_NEAR(summary.at("sum_sq_torque").get<double>(), integral, 1e-12 * integral);
  // The stance leg alternates L, R, L... at the impacts; hip_x keeps growing
  // in the world while hip_x_rel starts again from behind the ankle.
  int switches = 0;
  for (size_t i = 1; i < csv.rows.size(); ++i) {
    switches += csv.rows[i][1] != csv.rows[i - 1][1];
    EXPECT_GT(csv.Number(i, "hip_x"), csv.Number(i - 1, "hip_x") - 1e-3) << "row " << i;
  }
  EXPECT_EQ(csv.rows.front()[1], "L");
  EXPECT_EQ(switches, steps);
  EXPECT_GT(csv.Number(csv.rows.size() - 1, "hip_x"), csv.Number(0, "hip_x") + 0.8);
  // 17 significant digits: the grid times come back exactly.
  EXPECT_EQ(csv.Number(37, "t"), 37 * 0.01);
}

TEST_F(SimulateToolTest, DefaultsAreTheConventions) {
  // Everything but the controller at its default (rhc does not exist yet).
  const auto r = RunTool("simulate", "--controller=pd --gait=" + gait_path_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.out);
  const json& o = summary.at("options");
  EXPECT_EQ(o.at("duration_s").get<double>(), 6.0);
  EXPECT_EQ(o.at("impulse_ns").get<double>(), 0.0);
  EXPECT_EQ(o.at("impulse_time_s").get<double>(), 2.21);
  EXPECT_EQ(o.at("impulse_duration_s").get<double>(), 0.01);
  EXPECT_EQ(o.at("torso_mass_scale").get<double>(), 1.0);
  EXPECT_EQ(o.at("control_period_s").get<double>(), 0.01);
  EXPECT_EQ(summary.at("start").get<std::string>(), "gait");
  EXPECT_EQ(summary.at("pd_kp").get<double>(), 1000.0);
  EXPECT_EQ(summary.at("pd_kd").get<double>(), 10.0);
  // The PD's other defaults are PdOptions'.
  const PdOptions pd;
  EXPECT_EQ(summary.at("pd_rate").get<std::string>(), PdRateName(pd.rate));
  EXPECT_EQ(summary.at("pd_reference").get<std::string>(), PdReferenceName(pd.reference));
  EXPECT_EQ(summary.at("pd_past_end").get<std::string>(), PdPastEndName(pd.past_end));
  EXPECT_EQ(summary.at("pd_feedforward").get<bool>(), pd.feedforward);
}

TEST_F(SimulateToolTest, PdFlagsReachTheControllerAndItsSummary) {
  const std::string pd =
      "--controller=pd --duration_s=0.5 --pd_rate=continuous --pd_ankle_torque_limit_nm=inf "
      "--pd_knee_hip_torque_limit_nm=300 --pd_feedforward=false --pd_reference=hip_x "
      "--pd_past_end=extrapolate --gait=" + gait_path_;
  const auto r = RunTool("simulate", pd + Outputs());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.out);
  EXPECT_EQ(summary.at("pd_rate").get<std::string>(), "continuous");
  EXPECT_TRUE(summary.at("pd_ankle_torque_limit_nm").is_null());  // inf: none
  EXPECT_EQ(summary.at("pd_knee_hip_torque_limit_nm").get<double>(), 300.0);
  EXPECT_FALSE(summary.at("pd_feedforward").get<bool>());
  EXPECT_EQ(summary.at("pd_reference").get<std::string>(), "hip_x");
  EXPECT_EQ(summary.at("pd_past_end").get<std::string>(), "extrapolate");
  // The flags change the run: the same run sampled is another run.
  const auto sampled = RunTool("simulate", pd + " --pd_rate=sampled");
  ASSERT_EQ(sampled.exit_code, 0) << sampled.err;
  EXPECT_NE(json::parse(sampled.out).at("sum_sq_torque").get<double>(),
            summary.at("sum_sq_torque").get<double>());
  // The time series has the centre of mass.
  const Csv csv = ParseCsv(testing::ReadFile(csv_path_));
  for (const char* column : {"com_x", "com_x_rel", "com_y", "com_vx", "com_vy"}) {
    EXPECT_GE(csv.Column(column), 0) << column;
  }
  EXPECT_NEAR(csv.Number(0, "com_x"), csv.Number(0, "stance_foot_x") + csv.Number(0, "com_x_rel"),
              1e-12);
}

TEST_F(SimulateToolTest, RhcIsTheDefaultAndReportsItsSolves) {
  const auto r = RunTool("simulate", "--duration_s=0.3 --gait=" + gait_path_ + Outputs());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(testing::ReadFile(json_path_));
  EXPECT_EQ(summary.at("controller").get<std::string>(), "rhc");
  const json& solve_us = summary.at("solve_us");
  EXPECT_GT(solve_us.at("median").get<double>(), 0.0);
  EXPECT_GE(solve_us.at("p99").get<double>(), solve_us.at("median").get<double>());
  EXPECT_GE(solve_us.at("max").get<double>(), solve_us.at("p99").get<double>());
  EXPECT_TRUE(summary.contains("rhc_max_dynamics_defect_nm"));
  EXPECT_EQ(summary.at("rhc_failed_solves").get<double>(), 0.0);
  EXPECT_EQ(summary.at("rhc_iteration_limit_hits").get<double>(), 0.0);
  EXPECT_TRUE(summary.contains("rhc_max_torque_bound_violation_nm"));
}

TEST_F(SimulateToolTest, RhcSettingIsValidated) {
  const auto r = RunTool("simulate", "--rhc_setting=magic --gait=" + gait_path_ + Outputs());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--rhc_setting"), std::string::npos) << r.err;
  EXPECT_FALSE(testing::FileExists(csv_path_));
  EXPECT_FALSE(testing::FileExists(json_path_));
}

TEST_F(SimulateToolTest, AFallIsAResultWithItsReason) {
  // No gains: the robot collapses.
  const auto r = RunTool("simulate", "--controller=pd --pd_kp=0 --pd_kd=0 --gait=" + gait_path_ +
                                         Outputs());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(testing::ReadFile(json_path_));
  EXPECT_TRUE(summary.at("fell").get<bool>());
  EXPECT_TRUE(summary.at("fall_reason").is_string());
  EXPECT_FALSE(summary.at("fall_reason").get<std::string>().empty());
  EXPECT_LT(summary.at("fall_time").get<double>(), 6.0);
  EXPECT_EQ(summary.at("duration").get<double>(), summary.at("fall_time").get<double>());
  const Csv csv = ParseCsv(testing::ReadFile(csv_path_));
  EXPECT_EQ(csv.Number(csv.rows.size() - 1, "t"), summary.at("fall_time").get<double>());
}

TEST_F(SimulateToolTest, StartsFromRestWhenAsked) {
  const auto r = RunTool("simulate", "--controller=pd --start=rest --duration_s=0.05 --gait=" +
                                         gait_path_ + Outputs());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = ParseCsv(testing::ReadFile(csv_path_));
  for (const char* column : {"q1", "q2", "q3", "q4", "q5", "qd1", "qd5"}) {
    EXPECT_EQ(csv.Number(0, column), 0.0) << column;
  }
}

// --start=state with the gait's row 0 is --start=gait, bit for bit; every
// impact's post-impact state is in the summary, at its Poincare error from
// row 0.
TEST_F(SimulateToolTest, StartsFromAGivenStateAndReportsThePostImpactStates) {
  const Gait gait = testing::MakeTestGait();
  std::string q0, qd0;
  for (int i = 0; i < kNumJoints; ++i) {
    q0 += (i ? "," : "") + FormatDouble(gait.nodes.front().q(i));
    qd0 += (i ? "," : "") + FormatDouble(gait.nodes.front().qd(i));
  }
  const std::string common = "--controller=pd --duration_s=1.5 --gait=" + gait_path_;
  const auto from_gait = RunTool("simulate", common);
  ASSERT_EQ(from_gait.exit_code, 0) << from_gait.err;
  const auto from_state =
      RunTool("simulate", common + " --start=state --q0=" + q0 + " --qd0=" + qd0 + Outputs());
  ASSERT_EQ(from_state.exit_code, 0) << from_state.err;
  const json a = json::parse(from_gait.out);
  const json b = json::parse(from_state.out);
  EXPECT_EQ(b.at("start").get<std::string>(), "state");
  ASSERT_GE(b.at("steps").get<int>(), 1);
  for (const char* key : {"steps", "sum_sq_torque", "impact_times", "post_impact_states",
                          "poincare_error", "final_hip_x"}) {
    EXPECT_EQ(a.at(key), b.at(key)) << key;
  }
  const Csv csv = ParseCsv(testing::ReadFile(csv_path_));
  for (int i = 0; i < kNumJoints; ++i) {
    EXPECT_EQ(csv.Number(0, "q" + std::to_string(i + 1)), gait.nodes.front().q(i));
    EXPECT_EQ(csv.Number(0, "qd" + std::to_string(i + 1)), gait.nodes.front().qd(i));
  }
  const json& states = b.at("post_impact_states");
  ASSERT_EQ(states.size(), b.at("impact_times").size());
  for (size_t k = 0; k < states.size(); ++k) {
    ASSERT_EQ(states[k].size(), 10u);
    double sq = 0.0;
    for (int i = 0; i < kNumJoints; ++i) {
      sq += std::pow(states[k][i].get<double>() - gait.nodes.front().q(i), 2);
      sq += std::pow(states[k][5 + i].get<double>() - gait.nodes.front().qd(i), 2);
    }
    EXPECT_NEAR(std::sqrt(sq), b.at("poincare_error")[k].get<double>(), 1e-12) << k;
  }
  // A different start state is a different run.
  const auto leaned = RunTool("simulate", common + " --start=state --q0=0.05,0,0,0,0 "
                                                   "--qd0=0,0,0,0,0 --duration_s=0.05");
  ASSERT_EQ(leaned.exit_code, 0) << leaned.err;
  EXPECT_EQ(json::parse(leaned.out).at("start").get<std::string>(), "state");
}

// --- Bad input -----------------------------------------------------------------------------
TEST_F(SimulateToolTest, MalformedGaitIsRejectedWithFileAndLine) {
  // The row at t = 0.032 (j = 2) gets a bad number; the message must give
  // its line.
  std::string text = FormatGait(testing::MakeTestGait());
  std::stringstream in(text);
  std::string line, out;
  int number = 0, bad_line = 0;
  while (std::getline(in, line)) {
    ++number;
    if (bad_line == 0 && line.rfind("0.032", 0) == 0) {
      line.replace(0, 5, "0.0x2");
      bad_line = number;
    }
    out += line + "\n";
  }
  ASSERT_GT(bad_line, 0);
  std::string error;
  ASSERT_TRUE(WriteFileAtomically(gait_path_, out, &error)) << error;
  const auto r = RunTool("simulate", "--controller=pd --gait=" + gait_path_ + Outputs());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(gait_path_ + ":" + std::to_string(bad_line) + ":"), std::string::npos)
      << r.err;
  EXPECT_FALSE(testing::FileExists(csv_path_));
  EXPECT_FALSE(testing::FileExists(json_path_));
}

TEST_F(SimulateToolTest, NonPeriodicGaitIsRejected) {
  Gait gait = testing::MakeTestGait();
  gait.nodes.front().qd(2) += 1e-3;  // x(0) != Delta(x(N))
  std::string error;
  ASSERT_TRUE(WriteGaitFile(gait_path_, gait, &error)) << error;
  const auto r = RunTool("simulate", "--controller=pd --gait=" + gait_path_ + Outputs());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(gait_path_), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("periodic"), std::string::npos) << r.err;
  EXPECT_FALSE(testing::FileExists(csv_path_));
  // A looser tolerance accepts it.
  const auto loose = RunTool("simulate", "--controller=pd --duration_s=0.1 "
                                         "--gait_periodicity_tolerance=1e-2 --gait=" + gait_path_);
  EXPECT_EQ(loose.exit_code, 0) << loose.err;
}

}  // namespace
}  // namespace biped
