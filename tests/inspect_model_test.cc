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

}  // namespace
}  // namespace biped
