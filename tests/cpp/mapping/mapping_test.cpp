#include <gtest/gtest.h>

#include <random>

#include "mapping/local_mapper.h"

namespace sp {
namespace {

constexpr int kPoints = 120;
const PinholeOptions kIntrinsics{500.0, 500.0, 320.0, 240.0, 0, 0, 0, 0, 0};

// Keyframes at x = 0, 0.05, ... looking down +z, all seeing the same points on the same level.
void fill_redundant_map(Map& map, int keyframes, const std::vector<double>& scales) {
  const PinholeCamera camera(kIntrinsics, 640, 480);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-1.0, 1.0), z(3.0, 5.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < kPoints; ++i) points.emplace_back(xy(rng), 0.7 * xy(rng), z(rng));
  cv::RNG descriptor_rng(5);
  cv::Mat descriptors(kPoints, OrbExtractor::kDescriptorBytes, CV_8UC1);
  descriptor_rng.fill(descriptors, cv::RNG::UNIFORM, 0, 256);
  for (int k = 0; k < keyframes; ++k) {
    KeyFrame kf;
    kf.T_cw = se3_from_translation_quaternion({-0.05 * k, 0, 0}, Eigen::Quaterniond::Identity());
    for (const Eigen::Vector3d& X : points) {
      const Eigen::Vector2d uv = camera.project_undistorted(kf.T_cw * X);
      cv::KeyPoint kp(static_cast<float>(uv.x()), static_cast<float>(uv.y()), 31.0f);
      kp.octave = 0;
      kf.features.keypoints.push_back(kp);
      kf.features.undistorted.push_back(uv);
    }
    kf.features.descriptors = descriptors.clone();
    kf.depth.depth.assign(kPoints, DepthMeasurements::kNone);
    kf.depth.right_u.assign(kPoints, DepthMeasurements::kNone);
    map.add_keyframe(std::move(kf));
  }
  for (int i = 0; i < kPoints; ++i) {
    MapPoint p;
    p.position = points[static_cast<std::size_t>(i)];
    p.first_keyframe = 0;
    const Id id = map.add_point(std::move(p));
    for (int k = 0; k < keyframes; ++k) map.add_observation(id, k, i);
    map.update_point_statistics(id, scales);
  }
  for (int k = 0; k < keyframes; ++k) map.update_connections(k);
}

// The keyframe culling rule: a keyframe whose points are all seen by >= 3 other keyframes at the
// same scale is redundant and goes; the map's first keyframe and the newest stay.
TEST(LocalMapper, CullsRedundantKeyframesAndKeepsTheirPosesRelativeToTheParent) {
  const std::vector<double> scales{1.0, 1.2, 1.44};
  Map map;
  fill_redundant_map(map, 6, scales);
  const PinholeCamera camera(kIntrinsics, 640, 480);
  LocalMapper mapper(MappingOptions{}, ProjectionModel{500, 500, 320, 240, 40}, camera, scales);
  const MappingStats stats = mapper.process(5, map);
  EXPECT_GE(stats.culled_keyframes, 1u);
  EXPECT_NE(map.keyframe(0), nullptr);  // the first keyframe is never culled
  EXPECT_NE(map.keyframe(5), nullptr);  // nor the one being processed
  for (const auto& [id, retired] : mapper.retired()) {
    EXPECT_EQ(map.keyframe(id), nullptr);
    const KeyFrame* parent = map.keyframe(retired.first);
    ASSERT_NE(parent, nullptr);
    // id was at x = 0.05 * id: its pose relative to the parent is a pure translation.
    const SE3 T_kw = retired.second * parent->T_cw;
    EXPECT_NEAR(T_kw.translation().x(), -0.05 * static_cast<double>(id), 1e-6);
  }
}

TEST(LocalMapper, KeepsKeyframesWithTheirOwnPoints) {
  const std::vector<double> scales{1.0, 1.2, 1.44};
  Map map;
  fill_redundant_map(map, 3, scales);  // each point seen by only 2 others: nothing is redundant
  const PinholeCamera camera(kIntrinsics, 640, 480);
  LocalMapper mapper(MappingOptions{}, ProjectionModel{500, 500, 320, 240, 40}, camera, scales);
  EXPECT_EQ(mapper.process(2, map).culled_keyframes, 0u);
  EXPECT_EQ(map.keyframes().size(), 3u);
}

}  // namespace
}  // namespace sp
