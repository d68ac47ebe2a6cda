// inspect_model's command-line contract (docs/conventions.md).
#include <cctype>
#include <cmath>
#include <ostream>
#include <string>

#include "biped/model.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tool_runner.h"

namespace biped {
namespace {

using nlohmann::json;
using testing::RunTool;

TEST(InspectModelTest, PrintsTheModelAsOneLineOfJson) {
  const auto r = RunTool("inspect_model",
                         "--q=0.1,-0.2,0.1,-0.3,0.2 --qd=0.5,0,0,1,0 --u=0,10,0,0,0 --fx_hip=5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::CountLines(r.out), 1);
  const json j = json::parse(r.out);
  const BipedModel model;
  const Vec5<double> q(0.1, -0.2, 0.1, -0.3, 0.2), qd(0.5, 0, 0, 1, 0), u(0, 10, 0, 0, 0);
  const Mat5<double> M = model.MassMatrix(q);
  for (int i = 0; i < 5; ++i) {  // 17 digits: exact
    for (int k = 0; k < 5; ++k) EXPECT_EQ(j.at("M").at(i).at(k).get<double>(), M(i, k));
  }
  const Vec5<double> qdd = model.ForwardDynamics(q, qd, u, Vec2<double>(5, 0));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(j.at("qdd").at(i).get<double>(), qdd(i));
  const ImpactResult<double> imp = model.Impact(q, qd);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(j.at("impact_qd_plus").at(i).get<double>(), imp.qd_plus(i));
  EXPECT_EQ(j.at("impulse").at(1).get<double>(), imp.impulse(1));
  for (const char* key : {"h", "swing_foot", "hip", "grf", "impact_q_plus", "kinematics"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
}

TEST(InspectModelTest, DefaultIsThePaperPreImpactPostureOnTheGround) {
  const auto r = RunTool("inspect_model", "--q=qf");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_LT(std::abs(j.at("swing_foot").at(1).get<double>()), 1e-12);
  EXPECT_NEAR(j.at("swing_foot").at(0).get<double>(), 0.431943, 1e-6);
}

TEST(InspectModelTest, TorsoMassScaleChangesTheWeight) {
  const auto r = RunTool("inspect_model", "--q=zero --torso_mass_scale=1.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(json::parse(r.out).at("grf").at(1).get<double>(), (75.0 + 2 * 5.68 + 2 * 6.9) * 9.81,
              1e-9);
}

struct BadInput {
  const char* args;
  const char* flag;  // the message must name it
};
void PrintTo(const BadInput& c, std::ostream* os) { *os << c.args; }


class InspectModelBadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(InspectModelBadInputTest, IsRejectedWithOneLineNamingTheFlag) {
  const auto r = RunTool("inspect_model", GetParam().args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(GetParam().flag), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    Flags, InspectModelBadInputTest,
    ::testing::Values(BadInput{"--q=1,2,3", "--q"}, BadInput{"--q=1,2,3,4,5,6", "--q"},
                      BadInput{"--q=a,0,0,0,0", "--q"}, BadInput{"--q=nan,0,0,0,0", "--q"},
                      BadInput{"--qd=0,0,inf,0,0", "--qd"}, BadInput{"--u=0,,0,0,0", "--u"},
                      BadInput{"--u=0,0,0,0,0,", "--u"},
                      BadInput{"--torso_mass_scale=0", "--torso_mass_scale"},
                      BadInput{"--torso_mass_scale=-1", "--torso_mass_scale"},
                      BadInput{"--torso_mass_scale=nan", "--torso_mass_scale"},
                      BadInput{"--torso_mass_scale=abc", "torso_mass_scale"},
                      BadInput{"--fx_hip=inf", "--fx_hip"},
                      BadInput{"--no_such_flag=1", "no_such_flag"}),
    [](const ::testing::TestParamInfo<BadInput>& info) {
      return testing::FlagCaseName(info.param.flag, info.index);
    });

}  // namespace
}  // namespace biped
