#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/feature_log.h"
#include "support/temp_dir.h"

namespace sp {
namespace {

using sp::testing::TempDir;

std::vector<nlohmann::json> read_lines(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

TEST(FeatureLog, WritesAVersionedHeaderThenOneLinePerFrame) {
  TempDir dir;
  const auto file = dir / "features.jsonl";
  FrameView frame;
  frame.index = 7;
  frame.stamp = Timestamp::from_nanoseconds(1'305'031'229'528'748'000);
  frame.map = 1;
  frame.keypoints = {cv::KeyPoint(cv::Point2f(10.256F, 20.5F), 31.0F, -1, 0, 0),
                     cv::KeyPoint(cv::Point2f(300.0F, 400.125F), 37.2F, -1, 0, 2)};
  frame.points = {42, -1};
  {
    FeatureLog log(file);
    log.write(frame);
    frame.index = 8;
    log.write(frame);
  }
  const std::vector<nlohmann::json> lines = read_lines(file);
  ASSERT_EQ(lines.size(), 3U);
  EXPECT_EQ(lines[0]["format"], "stillpoint-features");
  EXPECT_EQ(lines[0]["version"], kFeatureLogVersion);
  EXPECT_EQ(lines[1]["frame"], 7);
  EXPECT_EQ(lines[2]["frame"], 8);
  EXPECT_EQ(lines[1]["map"], 1);
  EXPECT_NEAR(lines[1]["t"].get<double>(), 1305031229.528748, 1e-6);
  EXPECT_EQ(lines[1]["x"], nlohmann::json({10.26, 300.0}));  // 1/100 px
  EXPECT_EQ(lines[1]["y"], nlohmann::json({20.5, 400.13}));
  EXPECT_EQ(lines[1]["level"], nlohmann::json({0, 2}));
  EXPECT_EQ(lines[1]["point"], nlohmann::json({42, -1}));
}

TEST(FeatureLog, AFileThatCannotBeCreatedIsAnErrorNamingIt) {
  TempDir dir;
  const auto file = dir / "missing" / "features.jsonl";
  try {
    FeatureLog log(file);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sp
