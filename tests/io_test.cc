#include "biped/io.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "gtest/gtest.h"
#include "nlohmann/json.hpp"

namespace biped {
namespace {

TEST(IoTest, FormattedDoublesRoundTrip) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  for (int i = 0; i < 1000; ++i) {
    const double v = u(rng) * std::pow(10.0, static_cast<int>(rng() % 20) - 10);
    EXPECT_EQ(std::strtod(FormatDouble(v).c_str(), nullptr), v);
  }
  EXPECT_EQ(FormatDouble(0.1), "0.10000000000000001");
}

TEST(IoTest, JsonWriterWritesParsableNestedValues) {
  Eigen::Matrix2d m;
  m << 1, 2, 3, 4;
  JsonWriter w;
  w.BeginObject()
      .Key("a").Value(1.5)
      .Key("m").Value(m)
      .Key("v").Value(Eigen::Vector3d(1, 2, 3))
      .Key("s").Value("x\"y")
      .Key("nan").Value(std::numeric_limits<double>::quiet_NaN())
      .Key("b").Value(true)
      .Key("list").BeginArray().Value(1).Value(2).EndArray()
      .EndObject();
  const nlohmann::json j = nlohmann::json::parse(w.str());
  EXPECT_EQ(j.at("a").get<double>(), 1.5);
  EXPECT_EQ(j.at("m").at(1).at(0).get<double>(), 3.0);
  EXPECT_EQ(j.at("v").get<std::vector<double>>(), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(j.at("s").get<std::string>(), "x\"y");
  EXPECT_TRUE(j.at("nan").is_null());
  EXPECT_TRUE(j.at("b").get<bool>());
  EXPECT_EQ(j.at("list").size(), 2u);
}

TEST(IoTest, AtomicWriteReplacesTheFileOrLeavesItAlone) {
  const std::string path = ::testing::TempDir() + "/io_test_atomic.txt";
  std::string error;
  ASSERT_TRUE(WriteFileAtomically(path, "first", &error)) << error;
  ASSERT_TRUE(WriteFileAtomically(path, "second", &error)) << error;
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  EXPECT_EQ(s.str(), "second");
  EXPECT_FALSE(WriteFileAtomically("/nonexistent-folder/x.txt", "x", &error));
  EXPECT_NE(error.find("/nonexistent-folder/x.txt"), std::string::npos) << error;
  std::remove(path.c_str());
}

}  // namespace
}  // namespace biped
