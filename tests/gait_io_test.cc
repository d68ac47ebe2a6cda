// The gait file format: round trip, interpolation, and malformed files that
// must fail with the file name and line.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "biped/gait.h"
#include "gtest/gtest.h"

namespace biped {
namespace {

// q(t) = sin(w t + phase_i): smooth, with exact derivatives at the nodes.
Gait SmoothGait(int n, double T) {
  Gait g;
  g.T = T;
  g.N = n;
  g.vd = 0.5;
  g.cost = 1.25;
  for (int j = 0; j <= n; ++j) {
    GaitNode node;
    node.t = j * T / n;
    for (int i = 0; i < kNumJoints; ++i) {
      const double w = 2.0 + i, phase = 0.3 * i;
      node.q(i) = std::sin(w * node.t + phase);
      node.qd(i) = w * std::cos(w * node.t + phase);
      node.qdd(i) = -w * w * std::sin(w * node.t + phase);
      node.u(i) = 10.0 * i + node.t;
    }
    g.nodes.push_back(node);
  }
  return g;
}

TEST(GaitIoTest, RoundTripsExactly) {
  Gait g = SmoothGait(6, 0.8);
  g.SetHeader("solver", "ceres");
  Gait back;
  std::string error;
  ASSERT_TRUE(ParseGait(FormatGait(g), "mem", &back, &error)) << error;
  EXPECT_EQ(back.T, g.T);
  EXPECT_EQ(back.N, g.N);
  EXPECT_EQ(back.cost, g.cost);
  ASSERT_EQ(back.nodes.size(), g.nodes.size());
  for (size_t j = 0; j < g.nodes.size(); ++j) {
    EXPECT_EQ(back.nodes[j].q, g.nodes[j].q);
    EXPECT_EQ(back.nodes[j].qdd, g.nodes[j].qdd);
    EXPECT_EQ(back.nodes[j].u, g.nodes[j].u);
  }
  ASSERT_EQ(back.header.size(), 5u);
  EXPECT_EQ(back.header[4], (std::pair<std::string, std::string>("solver", "ceres")));
}

TEST(GaitIoTest, ExtraColumnsAnywhereAreIgnored) {
  std::string text = FormatGait(SmoothGait(2, 1.0));
  // Add a column "extra" in front of every row.
  std::string out, line;
  std::stringstream in(text);
  while (std::getline(in, line)) {
    if (line[0] == '#') out += line + "\n";
    else if (line[0] == 't') out += "extra," + line + "\n";
    else out += "7," + line + "\n";
  }
  Gait g;
  std::string error;
  ASSERT_TRUE(ParseGait(out, "mem", &g, &error)) << error;
  EXPECT_EQ(g.nodes[2].t, 1.0);
}

TEST(GaitIoTest, InterpolationHitsNodesAndFollowsSmoothMotion) {
  const Gait g = SmoothGait(50, 0.8);
  for (int j = 0; j <= g.N; ++j) {
    const GaitState s = InterpolateGait(g, g.nodes[j].t);
    EXPECT_LT((s.q - g.nodes[j].q).norm(), 1e-14);
    EXPECT_LT((s.qd - g.nodes[j].qd).norm(), 1e-12);
  }
  for (double t = 0.0; t <= 0.8; t += 0.0137) {
    const GaitState s = InterpolateGait(g, t);
    for (int i = 0; i < kNumJoints; ++i) {
      const double w = 2.0 + i, phase = 0.3 * i;
      EXPECT_NEAR(s.q(i), std::sin(w * t + phase), 1e-6);
      EXPECT_NEAR(s.qd(i), w * std::cos(w * t + phase), 1e-4);
    }
  }
  // Clamped outside [0, T].
  EXPECT_LT((InterpolateGait(g, 5.0).q - g.nodes.back().q).norm(), 1e-14);
  EXPECT_LT((InterpolateGait(g, -1.0).q - g.nodes.front().q).norm(), 1e-14);
}

struct Malformed {
  const char* name;
  std::string text;
  int line;
  const char* says;
};

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(GaitIoTest, MalformedFilesFailWithFileAndLine) {
  const std::string good = FormatGait(SmoothGait(2, 1.0));
  // Lines: 1-4 header, 5 column names, 6-8 rows.
  std::string row7 = good.substr(0, good.rfind('\n', good.size() - 2) + 1);
  const std::vector<Malformed> cases = {
      {"no T", Replace(good, "# T=1\n", ""), 4, "missing or non-numeric header '# T"},
      {"bad N", Replace(good, "# N=2", "# N=2.5"), 5, "N must be an integer"},
      {"bad number", Replace(good, "0.5,", "abc,"), 7, "is not a finite number"},
      {"nan", Replace(good, "0.5,", "nan,"), 7, "is not a finite number"},
      {"short row", Replace(good, "\n1,", "\n1,2\n1,"), 8, "fields"},
      {"missing row", row7, 7, "expected N + 1 = 3 rows, got 2"},
      {"missing column", Replace(good, ",u5\n", ",x5\n"), 5, "missing column 'u5'"},
      {"wrong t", Replace(good, "\n0.5,", "\n0.6,"), 7, "should be at j T / N"},
      {"empty", "", 0, "no column header row"},
  };
  for (const Malformed& c : cases) {
    Gait g;
    std::string error;
    EXPECT_FALSE(ParseGait(c.text, "gait.csv", &g, &error)) << c.name;
    EXPECT_EQ(error.rfind("gait.csv:" + std::to_string(c.line) + ": ", 0), 0u)
        << c.name << ": " << error;
    EXPECT_NE(error.find(c.says), std::string::npos) << c.name << ": " << error;
  }
}

TEST(GaitIoTest, MissingFileNamesThePath) {
  Gait g;
  std::string error;
  EXPECT_FALSE(ReadGaitFile("/nonexistent/gait.csv", &g, &error));
  EXPECT_EQ(error.rfind("/nonexistent/gait.csv:0: cannot open", 0), 0u) << error;
}

TEST(GaitIoTest, WriteThenReadFile) {
  const std::string path = ::testing::TempDir() + "/gait_io_test.csv";
  const Gait g = SmoothGait(4, 0.7);
  std::string error;
  ASSERT_TRUE(WriteGaitFile(path, g, &error)) << error;
  Gait back;
  ASSERT_TRUE(ReadGaitFile(path, &back, &error)) << error;
  EXPECT_EQ(back.nodes[3].qd, g.nodes[3].qd);
  std::remove(path.c_str());
}

// GaitPeriodicityError against the model's impact map applied by hand: zero
// for a gait whose row 0 is Delta(row N), the largest entry of the mismatch
// otherwise (the committed gaits: see committed_gait_test.cc).
TEST(GaitIoTest, PeriodicityErrorIsTheLargestMismatchAfterTheImpact) {
  const BipedModel model;
  Gait g;
  g.N = 2;
  g.T = 0.8;
  g.nodes.resize(3);
  g.nodes[2].q = PaperPreImpactPosture(model);
  g.nodes[2].qd << 0.8, -0.5, 0.3, 1.0, -1.0;
  const ImpactResult<double> impact = model.Impact(g.nodes[2].q, g.nodes[2].qd);
  g.nodes[0].q = impact.q_plus;
  g.nodes[0].qd = impact.qd_plus;
  EXPECT_EQ(GaitPeriodicityError(model, g), 0.0);
  g.nodes[0].qd(3) += 2e-3;
  g.nodes[0].q(1) -= 1e-3;
  EXPECT_NEAR(GaitPeriodicityError(model, g), 2e-3, 1e-15);
}

}  // namespace
}  // namespace biped
