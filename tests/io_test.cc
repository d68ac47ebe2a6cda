#include "biped/io.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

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

// An independent parser reads back exactly what was written: every control
// character, quote and backslash, in values and in keys; doubles to the last
// bit (17 significant digits); non-finite numbers as null.
TEST(IoTest, JsonWriterRoundTripsThroughAStandardParser) {
  std::vector<std::string> strings = {"", "plain", "\"", "\\", "a\\\"b\"\\", "\\u0041",
                                      "a\rb", "/", "\x7f", "caf\xc3\xa9"};
  std::string all_controls;
  for (int c = 0x01; c <= 0x1f; ++c) {
    const std::string one(1, static_cast<char>(c));
    strings.push_back(one);
    strings.push_back("<" + one + ">");
    all_controls += one;
  }
  strings.push_back(all_controls + "\"\\");

  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  // NOTE: -0.0 is written "-0", which readers that keep integers apart (this
  // one, Python's json) read as the integer 0: equal, though not the same bits.
  std::vector<double> numbers = {0.0, -0.0, 1.0, -1.0, 0.1, 1.0 / 3.0, 2.21, 1e-300, -1e300,
                                 1e16 + 2, 9007199254740993.0, 123456789012345678.0,
                                 std::numeric_limits<double>::max(),
                                 std::numeric_limits<double>::lowest(),
                                 std::numeric_limits<double>::min(),
                                 std::numeric_limits<double>::denorm_min(),
                                 std::numeric_limits<double>::epsilon()};
  for (int i = 0; i < 1000; ++i) {
    numbers.push_back(std::ldexp(mantissa(rng), static_cast<int>(rng() % 2000) - 1000));
  }
  const std::vector<double> non_finite = {std::numeric_limits<double>::quiet_NaN(),
                                          std::numeric_limits<double>::infinity(),
                                          -std::numeric_limits<double>::infinity()};

  JsonWriter w;
  w.BeginObject().Key("strings").BeginArray();
  for (const std::string& s : strings) w.Value(s);
  w.EndArray().Key("keys").BeginObject();
  for (size_t i = 0; i < strings.size(); ++i) w.Key(strings[i]).Value(static_cast<int>(i));
  w.EndObject().Key("numbers").Value(numbers).Key("non_finite").Value(non_finite).EndObject();

  const nlohmann::json j = nlohmann::json::parse(w.str());
  ASSERT_EQ(j.at("strings").size(), strings.size());
  for (size_t i = 0; i < strings.size(); ++i) {
    EXPECT_EQ(j.at("strings").at(i).get<std::string>(), strings[i]) << "string " << i;
    EXPECT_EQ(j.at("keys").at(strings[i]).get<int>(), static_cast<int>(i)) << "key " << i;
  }
  // Every key is distinct, so the object has as many members as strings.
  EXPECT_EQ(j.at("keys").size(), strings.size());
  ASSERT_EQ(j.at("numbers").size(), numbers.size());
  for (size_t i = 0; i < numbers.size(); ++i) {
    EXPECT_EQ(j.at("numbers").at(i).get<double>(), numbers[i]) << FormatDouble(numbers[i]);
  }
  for (size_t i = 0; i < non_finite.size(); ++i) EXPECT_TRUE(j.at("non_finite").at(i).is_null());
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
