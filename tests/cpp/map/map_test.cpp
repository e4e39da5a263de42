#include <gtest/gtest.h>

#include "map/map.h"

namespace sp {
namespace {

KeyFrame keyframe_with(std::size_t keypoints, double x) {
  KeyFrame k;
  k.features.keypoints.resize(keypoints);
  k.features.descriptors = cv::Mat::zeros(static_cast<int>(keypoints), OrbExtractor::kDescriptorBytes, CV_8UC1);
  k.T_cw = se3_from_translation_quaternion({-x, 0, 0}, Eigen::Quaterniond::Identity());
  return k;
}

TEST(Map, ObservationsCovisibilityAndSpanningTree) {
  Map map;
  const Id a = map.add_keyframe(keyframe_with(40, 0.0));
  const Id b = map.add_keyframe(keyframe_with(40, 0.1));
  const Id c = map.add_keyframe(keyframe_with(40, 0.2));
  for (int i = 0; i < 20; ++i) {
    const Id p = map.add_point(MapPoint{});
    map.add_observation(p, a, i);
    map.add_observation(p, b, i);
    if (i < 5) map.add_observation(p, c, i);
  }
  map.update_connections(b);
  map.update_connections(c);
  EXPECT_EQ(map.keyframe(b)->covisible.at(a), 20);
  EXPECT_EQ(map.keyframe(a)->covisible.at(b), 20);
  // c shares only 5 (< the edge threshold): it keeps its strongest link anyway.
  EXPECT_EQ(map.keyframe(c)->covisible.size(), 1u);
  EXPECT_EQ(map.keyframe(b)->parent, a);
  EXPECT_EQ(map.best_covisible(a, 5).front(), b);
  map.keyframe(c)->parent = b;  // c hangs below b in the spanning tree
  map.erase_keyframe(b);
  EXPECT_EQ(map.keyframe(c)->parent, a);  // reattached to b's parent
  EXPECT_EQ(map.keyframe(a)->covisible.count(b), 0u);
  EXPECT_EQ(map.point(0)->observations.count(b), 0u);
}

TEST(Map, ReplaceMergesObservationsAndErasingFreesThePoint) {
  Map map;
  const Id a = map.add_keyframe(keyframe_with(4, 0.0));
  const Id b = map.add_keyframe(keyframe_with(4, 0.1));
  const Id p = map.add_point(MapPoint{});
  const Id q = map.add_point(MapPoint{});
  map.add_observation(p, a, 0);
  map.add_observation(q, b, 1);
  map.add_observation(q, a, 2);  // q is seen by a through another keypoint
  map.replace_point(p, q);
  EXPECT_EQ(map.point(p), nullptr);
  EXPECT_EQ(map.keyframe(a)->points[0], kNoId);  // a already saw q at keypoint 2
  EXPECT_EQ(map.keyframe(a)->points[2], q);
  map.erase_point(q);
  EXPECT_TRUE(map.points().empty());
  EXPECT_EQ(map.keyframe(b)->points[1], kNoId);
}

TEST(Map, LateMaskErasesPointsOnDynamicKeypointsAndBlocksNewObservations) {
  Map map;
  KeyFrame k = keyframe_with(3, 0.0);
  k.features.keypoints[0].pt = {10.f, 10.f};  // inside the mask
  k.features.keypoints[1].pt = {50.f, 50.f};  // outside
  k.features.keypoints[2].pt = {12.f, 11.f};  // inside, no point yet
  const Id a = map.add_keyframe(std::move(k));
  const Id b = map.add_keyframe(keyframe_with(3, 0.1));
  const Id person = map.add_point(MapPoint{});
  const Id wall = map.add_point(MapPoint{});
  map.add_observation(person, a, 0);
  map.add_observation(person, b, 0);
  map.add_observation(wall, a, 1);
  cv::Mat mask = cv::Mat::zeros(64, 64, CV_8UC1);
  mask(cv::Rect(5, 5, 15, 15)).setTo(255);
  EXPECT_EQ(map.mark_dynamic(a, mask), 1u);
  EXPECT_EQ(map.point(person), nullptr);  // gone from every keyframe
  EXPECT_EQ(map.keyframe(b)->points[0], kNoId);
  EXPECT_NE(map.point(wall), nullptr);
  EXPECT_TRUE(map.keyframe(a)->is_dynamic(2));
  EXPECT_FALSE(map.keyframe(a)->is_dynamic(1));
  EXPECT_FALSE(map.add_observation(wall, a, 2));  // a dynamic keypoint observes nothing
  EXPECT_EQ(map.keyframe(a)->points[2], kNoId);
}

TEST(Atlas, NewMapsKeepOldOnesValid) {
  Atlas atlas;
  Map& first = atlas.active();
  first.add_keyframe(keyframe_with(1, 0.0));
  for (int i = 0; i < 20; ++i) atlas.start_new_map();
  EXPECT_EQ(atlas.size(), 21u);
  EXPECT_EQ(first.keyframes().size(), 1u);  // the reference survived growth
  EXPECT_EQ(&atlas.map(0), &first);
}

}  // namespace
}  // namespace sp
