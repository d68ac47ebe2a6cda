// The gait library (index.csv and its gaits), the blend of two gaits at
// equal phase, the speed command, and the RHC following it in the closed
// loop.  The library is made in a temporary folder from the committed
// experiments' gait (vd = 0.5) and one more solved here at vd = 0.6 on the
// same problem (data/experiment_gait.flags).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "biped/gait.h"
#include "biped/gait_library.h"
#include "biped/pd_controller.h"
#include "biped/rhc_controller.h"
#include "biped/simulator.h"
#include "gtest/gtest.h"
#include "tool_runner.h"

namespace biped {
namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(BIPED_SOURCE_DIR) + "/data/";

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

std::string IndexRow(const Gait& g, const std::string& file) {
  return FormatDouble(g.vd) + "," + FormatDouble(g.T) + ",0.43," + FormatDouble(g.cost) +
         ",0,0,0," + file + "\n";
}

class GaitLibraryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(::testing::TempDir() + "/gait_library_" +
                           std::to_string(::getpid()));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    fs::copy_file(kData + "gait_vd0.5_experiment.csv", *dir_ + "/gait_vd0.50.csv");
    const auto r = testing::RunTool("optimize_gait", "--flagfile=" + kData +
                                                         "experiment_gait.flags --vd=0.6 --out=" +
                                                         *dir_ + "/gait_vd0.60.csv");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::string error;
    Gait a, b;
    ASSERT_TRUE(ReadGaitFile(*dir_ + "/gait_vd0.50.csv", &a, &error)) << error;
    ASSERT_TRUE(ReadGaitFile(*dir_ + "/gait_vd0.60.csv", &b, &error)) << error;
    WriteText(*dir_ + "/index.csv", std::string("# made by gait_library_test\n") +
                                        kGaitLibraryIndexHeader + "\n" +
                                        IndexRow(a, "gait_vd0.50.csv") +
                                        IndexRow(b, "gait_vd0.60.csv"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(ReadGaitLibrary(*dir_, &library_, &error)) << error;
  }
  // A folder of its own with the library's gaits and this index text.
  std::string LibraryWithIndex(const std::string& name, const std::string& index) {
    const std::string dir = *dir_ + "/" + name;
    fs::create_directories(dir);
    for (const char* file : {"gait_vd0.50.csv", "gait_vd0.60.csv"}) {
      fs::copy_file(*dir_ + "/" + file, dir + "/" + file, fs::copy_options::overwrite_existing);
    }
    WriteText(dir + "/index.csv", index);
    return dir;
  }
  std::string ReadError(const std::string& dir) {
    GaitLibrary library;
    std::string error;
    EXPECT_FALSE(ReadGaitLibrary(dir, &library, &error));
    return error;
  }

  static std::string* dir_;
  GaitLibrary library_;
};
std::string* GaitLibraryTest::dir_ = nullptr;

TEST_F(GaitLibraryTest, ReadsTheIndexAndItsGaits) {
  ASSERT_EQ(library_.gaits.size(), 2u);
  EXPECT_EQ(library_.gaits[0].vd_mps, 0.5);
  EXPECT_EQ(library_.gaits[1].vd_mps, 0.6);
  EXPECT_EQ(library_.gaits[1].file, "gait_vd0.60.csv");
  EXPECT_EQ(library_.gaits[1].gait.N, 50);
  EXPECT_EQ(library_.gaits[1].gait.vd, 0.6);
  // The paper's problem fixes qf: the same step in less time.
  EXPECT_LT(library_.gaits[1].T_s, library_.gaits[0].T_s);
  EXPECT_EQ(library_.min_vd(), 0.5);
  EXPECT_EQ(library_.max_vd(), 0.6);
}

TEST_F(GaitLibraryTest, NamesTheFileAndLineOfBadInput) {
  const std::string header = std::string(kGaitLibraryIndexHeader) + "\n";
  const std::string row5 =
      "0.5," + FormatDouble(library_.gaits[0].T_s) + ",0,0,0,0,0,gait_vd0.50.csv\n";
  const std::string row6 =
      "0.6," + FormatDouble(library_.gaits[1].T_s) + ",0,0,0,0,0,gait_vd0.60.csv\n";
  std::string dir = LibraryWithIndex("unsorted", header + row6 + row5);
  EXPECT_EQ(ReadError(dir).rfind(dir + "/index.csv:3: vd_mps 0.5 not above", 0), 0u)
      << ReadError(dir);
  dir = LibraryWithIndex("header", "vd,T,file\n" + row5);
  EXPECT_EQ(ReadError(dir).rfind(dir + "/index.csv:1: expected the header", 0), 0u);
  dir = LibraryWithIndex("fields", header + "0.5,0.8,gait_vd0.50.csv\n");
  EXPECT_EQ(ReadError(dir).rfind(dir + "/index.csv:2: expected 8 fields", 0), 0u);
  dir = LibraryWithIndex("number", header + "0.5,x,0,0,0,0,0,gait_vd0.50.csv\n");
  EXPECT_EQ(ReadError(dir).rfind(dir + "/index.csv:2: field 2 ('x')", 0), 0u);
  dir = LibraryWithIndex("missing", header + row5 + "0.7,0.6,0,0,0,0,0,gait_vd0.70.csv\n");
  EXPECT_EQ(ReadError(dir).rfind(dir + "/gait_vd0.70.csv:0:", 0), 0u) << ReadError(dir);
  dir = LibraryWithIndex("vd", header + "0.55," + FormatDouble(library_.gaits[1].T_s) +
                                   ",0,0,0,0,0,gait_vd0.60.csv\n");
  EXPECT_EQ(ReadError(dir).rfind(dir + "/index.csv:2: vd_mps 0.55 but", 0), 0u);
  dir = LibraryWithIndex("T", header + "0.5,0.7,0,0,0,0,0,gait_vd0.50.csv\n");
  EXPECT_EQ(ReadError(dir).rfind(dir + "/index.csv:2: T_s 0.7 but", 0), 0u);
  dir = LibraryWithIndex("empty", header);
  EXPECT_EQ(ReadError(dir).rfind(dir + "/index.csv:1: no gait rows", 0), 0u);
  dir = LibraryWithIndex("malformed", header + row5 + row6);
  WriteText(dir + "/gait_vd0.60.csv", "# T=0.7\nnot a gait\n");
  EXPECT_EQ(ReadError(dir).rfind(dir + "/gait_vd0.60.csv:", 0), 0u) << ReadError(dir);
  EXPECT_EQ(ReadError(*dir_ + "/no_such").rfind(*dir_ + "/no_such/index.csv:0:", 0), 0u);
}

TEST_F(GaitLibraryTest, AtALibrarySpeedTheGaitItselfBetweenTheBlend) {
  const Gait& a = library_.gaits[0].gait;
  const Gait& b = library_.gaits[1].gait;
  const Gait at_a = GaitForSpeed(library_, 0.5);
  EXPECT_EQ(FormatGait(at_a), FormatGait(a));
  EXPECT_EQ(FormatGait(GaitForSpeed(library_, 0.6)), FormatGait(b));
  const Gait mid = GaitForSpeed(library_, 0.55);
  EXPECT_DOUBLE_EQ(mid.T, 0.5 * (a.T + b.T));
  EXPECT_DOUBLE_EQ(mid.vd, 0.55);
  ASSERT_EQ(mid.N, a.N);
  double largest_difference = 0.0;
  for (int k = 0; k <= a.N; ++k) {
    const GaitNode& n = mid.nodes[k];
    EXPECT_DOUBLE_EQ(n.t, mid.T * k / mid.N);
    for (int i = 0; i < kNumJoints; ++i) {
      EXPECT_NEAR(n.q(i), 0.5 * (a.nodes[k].q(i) + b.nodes[k].q(i)), 1e-12);
      EXPECT_NEAR(n.qd(i), 0.5 * (a.nodes[k].qd(i) + b.nodes[k].qd(i)), 1e-12);
      EXPECT_NEAR(n.u(i), 0.5 * (a.nodes[k].u(i) + b.nodes[k].u(i)), 1e-9);
      largest_difference = std::max(largest_difference, std::abs(a.nodes[k].qd(i) -
                                                                 b.nodes[k].qd(i)));
    }
  }
  EXPECT_GT(largest_difference, 0.01);  // the two gaits differ
  // Between the two at equal phase, on the interpolant too: the hip's rate.
  const BipedModel model;
  for (double s : {0.25, 0.5, 0.75}) {
    const auto hip_vx = [&](const Gait& g) {
      const GaitState x = InterpolateGait(g, s * g.T);
      return model.Velocity(Point::kHip, x.q, x.qd)(0);
    };
    EXPECT_GT(hip_vx(mid), std::min(hip_vx(a), hip_vx(b))) << s;
    EXPECT_LT(hip_vx(mid), std::max(hip_vx(a), hip_vx(b))) << s;
  }
}

// SetReference(gait, vd) on an RHC built on another gait and vd solves as
// an RHC built on `gait` with vd: the same torque from the same state.
TEST_F(GaitLibraryTest, RhcSetReferenceIsTheRhcOfTheNewGait) {
  const BipedModel model;
  const Gait& slow = library_.gaits[0].gait;
  const Gait& fast = library_.gaits[1].gait;
  RhcOptions options;
  RhcController switched(model, slow, options);
  options.vd_mps = 0.6;
  RhcController built(model, fast, options);
  ASSERT_TRUE(switched.SetReference(fast, 0.6));
  for (int k : {0, 10, 25}) {
    ControllerInput in;
    in.t = k * 0.01;
    in.q = fast.nodes[k].q;
    in.qd = fast.nodes[k].qd;
    const Vec5<double> u = switched.Compute(in);
    const Vec5<double> expected = built.Compute(in);
    EXPECT_LT((u - expected).cwiseAbs().maxCoeff(), 1e-6) << k << ": " << u.transpose()
                                                           << " vs " << expected.transpose();
    EXPECT_EQ(switched.last_reference(), built.last_reference());
  }
  // And differs from the RHC that kept the slow gait.
  RhcController kept(model, slow, RhcOptions());
  ControllerInput in;
  in.q = fast.nodes[10].q;
  in.qd = fast.nodes[10].qd;
  EXPECT_GT((kept.Compute(in) - built.Compute(in)).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(SpeedCommandTest, ParsesPiecesAndRefusesMalformedOnes) {
  SpeedCommand c;
  std::string why;
  ASSERT_TRUE(ParseSpeedCommand("0:0.5,4:0.8,8:0.4", &c, &why)) << why;
  EXPECT_EQ(c.t_s, (std::vector<double>{0, 4, 8}));
  EXPECT_EQ(c.v_mps, (std::vector<double>{0.5, 0.8, 0.4}));
  EXPECT_EQ(c.PieceAt(0.0), 0);
  EXPECT_EQ(c.PieceAt(3.999), 0);
  EXPECT_EQ(c.PieceAt(4.0), 1);
  EXPECT_EQ(c.PieceAt(100.0), 2);
  for (const char* bad : {"", "0.5", "1:0.5", "0:0.5,4:0.8,4:0.4", "0:0.5,3:0.6,2:0.7",
                          "0:0.5,", "0:x", "0:-0.5", "0:0", "0:nan", "0:0.5,inf:0.6",
                          "0:0.5:1"}) {
    EXPECT_FALSE(ParseSpeedCommand(bad, &c, &why)) << bad;
  }
  EXPECT_FALSE(ParseSpeedCommand("0:0.5,4:0.8,4:0.4", &c, &why));
  EXPECT_EQ(why, "times must be strictly increasing: 4 after 4");
}

// The closed loop (pinned foot, as the paper's model): a constant command at
// one of the library's speeds is today's run; a command of 0.6 walks at the
// 0.6 gait's speed, faster than at 0.5.
class SpeedCommandClosedLoopTest : public GaitLibraryTest {
 protected:
  SimulationResult Run(const std::string& command_text, Controller* plain = nullptr,
                       std::vector<double>* switch_times = nullptr,
                       SpeedSwitch when = SpeedSwitch::kAtImpact) {
    SpeedCommand command;
    std::string why;
    EXPECT_TRUE(ParseSpeedCommand(command_text, &command, &why)) << why;
    SimulationOptions options;
    options.duration_s = 4.0;
    options.fall.contact = ContactModel::kPinned;
    const CommandedGaits gaits(library_, command);
    const Gait& start_gait = gaits.gaits.front();
    InitialState start;
    start.state = {start_gait.nodes.front().q, start_gait.nodes.front().qd};
    const RobotState target{start_gait.nodes.front().q, start_gait.nodes.front().qd};
    if (plain != nullptr) return Simulate(options, start, target, plain);
    SpeedCommandController controller(
        std::make_unique<RhcController>(model_, start_gait, RhcOptions()), &gaits, when);
    SimulationResult r = Simulate(options, start, target, &controller);
    EXPECT_EQ(controller.switches(), static_cast<int>(controller.switch_times().size()));
    if (switch_times != nullptr) *switch_times = controller.switch_times();
    return r;
  }
  const BipedModel model_;
};

TEST_F(SpeedCommandClosedLoopTest, AConstantCommandAtALibrarySpeedIsTodaysRun) {
  RhcController today(model_, library_.gaits[0].gait, RhcOptions());
  const SimulationResult expected = Run("0:0.5", &today);
  const SimulationResult r = Run("0:0.5");
  ASSERT_FALSE(r.fell) << r.fall_detail;
  ASSERT_EQ(r.impacts.size(), expected.impacts.size());
  ASSERT_EQ(r.rows.size(), expected.rows.size());
  for (size_t k = 0; k < r.impacts.size(); ++k) {
    EXPECT_NEAR(r.impacts[k].t, expected.impacts[k].t, 1e-9);
    EXPECT_NEAR(r.impacts[k].step_length_m, expected.impacts[k].step_length_m, 1e-9);
  }
  EXPECT_NEAR(r.mean_speed_last_2s, expected.mean_speed_last_2s, 1e-9);
}

// A change to the same speed mid-step hands the RHC the same gait again
// (SetReference): the run goes on as if nothing happened.
TEST_F(SpeedCommandClosedLoopTest, ACommandToTheSameSpeedChangesNothing) {
  const SimulationResult expected = Run("0:0.5");
  std::vector<double> switches;
  const SimulationResult r = Run("0:0.5,1.505:0.5", nullptr, &switches, SpeedSwitch::kImmediate);
  ASSERT_EQ(switches.size(), 1u);
  ASSERT_EQ(r.impacts.size(), expected.impacts.size());
  for (size_t k = 0; k < r.impacts.size(); ++k) {
    EXPECT_EQ(r.impacts[k].t, expected.impacts[k].t);
    EXPECT_EQ(r.impacts[k].plus.qd, expected.impacts[k].plus.qd);
  }
}

TEST_F(SpeedCommandClosedLoopTest, FollowsAFasterCommand) {
  std::vector<double> switches;
  const SimulationResult slow = Run("0:0.5");
  const SimulationResult fast = Run("0:0.5,1:0.6", nullptr, &switches);
  // At the first impact after 1 s.
  ASSERT_EQ(switches.size(), 1u);
  const auto first_after =
      std::find_if(fast.impacts.begin(), fast.impacts.end(),
                   [](const ImpactRecord& impact) { return impact.t >= 1.0; });
  ASSERT_NE(first_after, fast.impacts.end());
  EXPECT_NEAR(switches[0], first_after->t, 1e-12);
  EXPECT_GT(switches[0], 1.0 + 0.01);
  ASSERT_FALSE(fast.fell) << fast.fall_detail;
  // The last 2 s: at the 0.6 gait's speed within 5 %, and faster than 0.5.
  EXPECT_NEAR(fast.mean_speed_last_2s, 0.6, 0.05 * 0.6);
  EXPECT_GT(fast.mean_speed_last_2s, slow.mean_speed_last_2s + 0.05);
}

TEST_F(SpeedCommandClosedLoopTest, ImmediateSwitchesAtTheCommandsTime) {
  std::vector<double> switches;
  const SimulationResult r = Run("0:0.5,1:0.6", nullptr, &switches, SpeedSwitch::kImmediate);
  ASSERT_EQ(switches.size(), 1u);
  EXPECT_NEAR(switches[0], 1.0, 1e-9);  // a control call (t = k * 10 ms)
  ASSERT_FALSE(r.fell) << r.fall_detail;
}

}  // namespace
}  // namespace biped
