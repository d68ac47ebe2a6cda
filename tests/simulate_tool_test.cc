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
#include "json_lite.h"
#include "test_gait.h"
#include "tool_runner.h"

namespace biped {
namespace {

using testing::Json;
using testing::ParseJson;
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
  const Json summary = ParseJson(summary_text);
  EXPECT_FALSE(summary["fell"].boolean);
  EXPECT_EQ(summary["fall_reason"].type, Json::Type::kNull);
  EXPECT_EQ(summary["fall_time"].type, Json::Type::kNull);
  EXPECT_EQ(summary["duration"].number, 2.0);
  const int steps = static_cast<int>(summary["steps"].number);
  EXPECT_GE(steps, 2);
  EXPECT_EQ(summary["poincare_error"].size(), static_cast<size_t>(steps));
  for (const char* key : {"median", "p99", "max"}) {
    EXPECT_EQ(summary["solve_us"][key].type, Json::Type::kNumber) << key;
  }
  for (const char* key : {"mean_speed_last_2s", "max_abs_xcop", "max_friction_ratio"}) {
    EXPECT_EQ(summary[key].type, Json::Type::kNumber) << key;
  }
  EXPECT_EQ(summary["controller"].string, "pd");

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
  EXPECT_NEAR(summary["sum_sq_torque"].number, integral, 1e-12 * integral);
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
  const Json summary = ParseJson(r.out);
  const Json& o = summary["options"];
  EXPECT_EQ(o["duration_s"].number, 6.0);
  EXPECT_EQ(o["impulse_ns"].number, 0.0);
  EXPECT_EQ(o["impulse_time_s"].number, 2.21);
  EXPECT_EQ(o["impulse_duration_s"].number, 0.01);
  EXPECT_EQ(o["torso_mass_scale"].number, 1.0);
  EXPECT_EQ(o["control_period_s"].number, 0.01);
  EXPECT_EQ(summary["start"].string, "gait");
  EXPECT_EQ(summary["pd_kp"].number, 1000.0);
  EXPECT_EQ(summary["pd_kd"].number, 10.0);
  // The PD's other defaults are PdOptions'.
  const PdOptions pd;
  EXPECT_EQ(summary["pd_rate"].string, PdRateName(pd.rate));
  EXPECT_EQ(summary["pd_reference"].string, PdReferenceName(pd.reference));
  EXPECT_EQ(summary["pd_past_end"].string, PdPastEndName(pd.past_end));
  EXPECT_EQ(summary["pd_feedforward"].boolean, pd.feedforward);
}

TEST_F(SimulateToolTest, PdFlagsReachTheControllerAndItsSummary) {
  const std::string pd =
      "--controller=pd --duration_s=0.5 --pd_rate=continuous --pd_ankle_torque_limit_nm=inf "
      "--pd_knee_hip_torque_limit_nm=300 --pd_feedforward=false --pd_reference=hip_x "
      "--pd_past_end=extrapolate --gait=" + gait_path_;
  const auto r = RunTool("simulate", pd + Outputs());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json summary = ParseJson(r.out);
  EXPECT_EQ(summary["pd_rate"].string, "continuous");
  EXPECT_EQ(summary["pd_ankle_torque_limit_nm"].type, Json::Type::kNull);  // inf: none
  EXPECT_EQ(summary["pd_knee_hip_torque_limit_nm"].number, 300.0);
  EXPECT_FALSE(summary["pd_feedforward"].boolean);
  EXPECT_EQ(summary["pd_reference"].string, "hip_x");
  EXPECT_EQ(summary["pd_past_end"].string, "extrapolate");
  // The flags change the run: the same run sampled is another run.
  const auto sampled = RunTool("simulate", pd + " --pd_rate=sampled");
  ASSERT_EQ(sampled.exit_code, 0) << sampled.err;
  EXPECT_NE(ParseJson(sampled.out)["sum_sq_torque"].number, summary["sum_sq_torque"].number);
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
  const Json summary = ParseJson(testing::ReadFile(json_path_));
  EXPECT_EQ(summary["controller"].string, "rhc");
  EXPECT_GT(summary["solve_us"]["median"].number, 0.0);
  EXPECT_GE(summary["solve_us"]["p99"].number, summary["solve_us"]["median"].number);
  EXPECT_GE(summary["solve_us"]["max"].number, summary["solve_us"]["p99"].number);
  EXPECT_TRUE(summary.Has("rhc_max_dynamics_defect_nm"));
  EXPECT_EQ(summary["rhc_failed_solves"].number, 0.0);
  EXPECT_EQ(summary["rhc_iteration_limit_hits"].number, 0.0);
  EXPECT_TRUE(summary.Has("rhc_max_torque_bound_violation_nm"));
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
  const Json summary = ParseJson(testing::ReadFile(json_path_));
  EXPECT_TRUE(summary["fell"].boolean);
  EXPECT_EQ(summary["fall_reason"].type, Json::Type::kString);
  EXPECT_FALSE(summary["fall_reason"].string.empty());
  EXPECT_LT(summary["fall_time"].number, 6.0);
  EXPECT_EQ(summary["duration"].number, summary["fall_time"].number);
  const Csv csv = ParseCsv(testing::ReadFile(csv_path_));
  EXPECT_EQ(csv.Number(csv.rows.size() - 1, "t"), summary["fall_time"].number);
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

// --- Bad input -----------------------------------------------------------------------------
struct BadInput {
  const char* args;  // "{gait}" stands for a good gait file
  const char* names;  // the message must contain it
};

// Test names show the arguments.
void PrintTo(const BadInput& input, std::ostream* os) { *os << input.args; }

class SimulateBadInputTest : public SimulateToolTest,
                             public ::testing::WithParamInterface<BadInput> {};

TEST_P(SimulateBadInputTest, IsRejectedWithOneLineAndNoOutput) {
  std::string args = GetParam().args;
  const size_t at = args.find("{gait}");
  if (at != std::string::npos) args.replace(at, 6, gait_path_);
  // Last: a flag given twice takes its last value.
  const auto r = RunTool("simulate", "--controller=pd" + Outputs() + " " + args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(GetParam().names), std::string::npos) << r.err;
  EXPECT_FALSE(testing::FileExists(csv_path_));
  EXPECT_FALSE(testing::FileExists(json_path_));
}

INSTANTIATE_TEST_SUITE_P(
    Flags, SimulateBadInputTest,
    ::testing::Values(
        BadInput{"--gait={gait} --controller=foo", "--controller"},
        BadInput{"--gait={gait} --start=walking", "--start"},
        BadInput{"--gait={gait} --duration_s=0", "--duration_s"},
        BadInput{"--gait={gait} --duration_s=-1", "--duration_s"},
        BadInput{"--gait={gait} --duration_s=inf", "--duration_s"},
        BadInput{"--gait={gait} --duration_s=abc", "duration_s"},
        BadInput{"--gait={gait} --control_period_s=0", "--control_period_s"},
        BadInput{"--gait={gait} --integration_step_s=0.002", "--integration_step_s"},
        BadInput{"--gait={gait} --torso_mass_scale=0", "--torso_mass_scale"},
        BadInput{"--gait={gait} --impulse_ns=nan", "--impulse_ns"},
        BadInput{"--gait={gait} --impulse_time_s=-1", "--impulse_time_s"},
        BadInput{"--gait={gait} --impulse_duration_s=0", "--impulse_duration_s"},
        BadInput{"--gait={gait} --friction_mu=0", "--friction_mu"},
        BadInput{"--gait={gait} --contact=glued", "--contact"},
        BadInput{"--gait={gait} --pd_kp=-1", "--pd_kp"},
        BadInput{"--gait={gait} --pd_kd=nan", "--pd_kd"},
        BadInput{"--gait={gait} --pd_rate=fast", "--pd_rate"},
        BadInput{"--gait={gait} --pd_ankle_torque_limit_nm=-1", "--pd_ankle_torque_limit_nm"},
        BadInput{"--gait={gait} --pd_ankle_torque_limit_nm=nan", "--pd_ankle_torque_limit_nm"},
        BadInput{"--gait={gait} --pd_knee_hip_torque_limit_nm=0",
                 "--pd_knee_hip_torque_limit_nm"},
        BadInput{"--gait={gait} --pd_reference=phase", "--pd_reference"},
        BadInput{"--gait={gait} --pd_past_end=wrap", "--pd_past_end"},
        BadInput{"--gait={gait} --controller=rhc --rhc_horizon_s=0", "--rhc_horizon_s"},
        BadInput{"--gait={gait} --controller=rhc --rhc_max_iterations=0", "--rhc_max_iterations"},
        BadInput{"--gait={gait} --no_such_flag=1", "no_such_flag"},
        BadInput{"--gait={gait} --out_csv=/no/such/folder/run.csv", "--out_csv"},
        BadInput{"--gait=/no/such/gait.csv", "/no/such/gait.csv:0:"}));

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
