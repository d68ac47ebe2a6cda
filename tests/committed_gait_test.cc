// The committed gaits obey the model, recomputed from the files alone:
// data/gait_vd0.5.csv (the paper's setting, Table 2) and
// data/gait_vd0.5_experiment.csv (the experiments' gait, whose landing holds
// on the interpolant too).  That they are what their flagfiles make:
// optimize_gait_test.
#include <algorithm>
#include <string>

#include "biped/gait.h"
#include "biped/model.h"
#include "gait_checks.h"
#include "gtest/gtest.h"

namespace biped {
namespace {

TEST(CommittedGaitTest, PaperGaitObeysTheModel) {
  const std::string path = std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5.csv";
  Gait gait;
  std::string error;
  ASSERT_TRUE(ReadGaitFile(path, &gait, &error)) << error;
  EXPECT_EQ(gait.N, 50);
  EXPECT_EQ(gait.vd, 0.5);
  testing::ExpectGaitObeysTheModel(gait, PaperPreImpactPosture(BipedModel()), 0.05);
}

TEST(CommittedGaitTest, ExperimentGaitObeysTheModelAndLandsOnTheInterpolant) {
  const std::string path = std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5_experiment.csv";
  Gait gait;
  std::string error;
  ASSERT_TRUE(ReadGaitFile(path, &gait, &error)) << error;
  EXPECT_EQ(gait.N, 50);
  EXPECT_EQ(gait.vd, 0.5);
  const BipedModel model;
  testing::ExpectGaitObeysTheModel(gait, PaperPreImpactPosture(model), 0.05);
  // Never below the ground between the nodes (1 ms), and above
  // min(5 mm, 0.2 m/s (T - t)) in the landing half up to the samples'
  // spacing; a transversal touchdown.
  EXPECT_GT(FindLowestSwingFootOnInterpolant(model, gait, 1e-3).height_m, -1e-6);
  for (double t = 0.5 * gait.T; t < gait.T; t += 1e-3) {
    const double height = model.Position(Point::kSwingFoot, InterpolateGait(gait, t).q)(1);
    EXPECT_GT(height, std::min(0.005, 0.2 * (gait.T - t)) - 1e-4) << "t = " << t;
  }
  EXPECT_LE(TouchdownVerticalVelocity(model, gait), -0.2);
}

// The literal gait's foot dips below the ground between its nodes (an early
// impact in continuous time): what the experiments' landing is for.
TEST(CommittedGaitTest, PaperGaitGrazesTheGroundBetweenItsNodes) {
  const std::string path = std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5.csv";
  Gait gait;
  std::string error;
  ASSERT_TRUE(ReadGaitFile(path, &gait, &error)) << error;
  EXPECT_LT(FindLowestSwingFootOnInterpolant(BipedModel(), gait, 1e-3).height_m, -1e-5);
}

}  // namespace
}  // namespace biped
