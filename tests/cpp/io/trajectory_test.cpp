#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "core/error.h"
#include "io/trajectory.h"
#include "support/temp_dir.h"

namespace sp {
namespace {

using sp::testing::TempDir;

TEST(Trajectory, WriteReadRoundTripKeepsStampsExactly) {
  TempDir dir;
  std::vector<StampedPose> poses;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d(1, 2, 3).normalized()));
    poses.push_back({Timestamp{1403715273262142976LL + i * 50000001LL},
                     se3_from_translation_quaternion({0.1 * i, -0.2 * i, 1.5}, q)});
  }
  const auto file = dir / "traj.txt";
  write_tum_trajectory(file, poses);
  EXPECT_FALSE(std::filesystem::exists(file.string() + ".partial"));
  const auto back = read_tum_trajectory(file);
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(back[i].stamp.ns, poses[i].stamp.ns);
    EXPECT_LT((back[i].T_wc.matrix() - poses[i].T_wc.matrix()).norm(), 1e-8);
  }
  std::ifstream in(file);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first.substr(0, 21), "1403715273.262142976 ");
}

void expect_error(const std::string& text, const std::string& fragment) {
  TempDir dir;
  const auto file = dir.write("t.txt", text);
  try {
    read_tum_trajectory(file);
    FAIL() << "expected an error containing " << fragment;
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Trajectory, MalformedFilesNameTheLine) {
  expect_error("# header\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n", "t.txt:3: expected 8 fields");
  expect_error("1.0 0 0 0 0 0 0 1\n2.0 0 nan 0 0 0 0 1\n", "t.txt:2: 'nan' is not a finite number");
  expect_error("1.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n", "t.txt:2: timestamp 1.0 does not increase");
  expect_error("2.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n", "t.txt:2: timestamp 1.0 does not increase");
  expect_error("1.0 0 0 0 0 0 0 2\n", "not of unit length");
  expect_error("# only a comment\n", "no poses");
  expect_error("x 0 0 0 0 0 0 1\n", "'x' is not a timestamp");
}

}  // namespace
}  // namespace sp
