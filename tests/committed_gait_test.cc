// The committed gait data/gait_vd0.5.csv (the paper's setting, Table 2) obeys
// the model, recomputed from the file alone.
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

}  // namespace
}  // namespace biped
