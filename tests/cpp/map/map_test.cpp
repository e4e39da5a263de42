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

// The motion check appends a confirmed static person's keypoints after those extracted outside the
// mask: a late mask leaves them alone, and when the person moves they are marked and their points go.
TEST(Map, KeypointsOfAStaticRegionSurviveTheLateMaskAndLeaveWhenTheRegionMoves) {
  Map map;
  KeyFrame k = keyframe_with(3, 0.0);
  for (cv::KeyPoint& keypoint : k.features.keypoints) keypoint.pt = {10.f, 10.f};  // all on the person
  const Id a = map.add_keyframe(std::move(k));
  std::vector<Id> points;
  for (int i = 0; i < 3; ++i) {
    points.push_back(map.add_point(MapPoint{}));
    map.add_observation(points.back(), a, i);
  }
  cv::Mat mask = cv::Mat::zeros(64, 64, CV_8UC1);
  mask(cv::Rect(5, 5, 15, 15)).setTo(255);
  EXPECT_EQ(map.mark_dynamic(a, mask, 1), 1u);  // keypoint 0 came from outside the (older) mask
  EXPECT_EQ(map.point(points[0]), nullptr);
  EXPECT_NE(map.point(points[1]), nullptr);
  EXPECT_EQ(map.mark_keypoints_dynamic(a, {1, 2, 7}), 2u);  // 7: no such keypoint, ignored
  EXPECT_EQ(map.point(points[1]), nullptr);
  EXPECT_EQ(map.point(points[2]), nullptr);
  EXPECT_TRUE(map.keyframe(a)->is_dynamic(0) && map.keyframe(a)->is_dynamic(2));
  EXPECT_EQ(map.mark_keypoints_dynamic(a + 100, {0}), 0u);  // a keyframe culled since
}

// A keyframe made under a carried (async) mask keeps the points it created out of tracking until
// its own segmentation cleans them (mark_dynamic) or a newer frame's segmentation says it will not
// come (release_awaiting); points of other keyframes are usable throughout.
TEST(Map, PointsOfAKeyframeAwaitingItsMaskAreNotForTrackingUntilItArrivesOrWillNot) {
  Map map;
  const auto awaiting_keyframe = [&](std::size_t frame, double x) {
    KeyFrame k = keyframe_with(2, x);
    k.frame_index = frame;
    k.awaiting_mask = true;
    k.features.keypoints[0].pt = {10.f, 10.f};  // on the person
    k.features.keypoints[1].pt = {50.f, 50.f};  // on the wall
    return map.add_keyframe(std::move(k));
  };
  const Id old_keyframe = map.add_keyframe(keyframe_with(1, -0.1));
  const Id a = awaiting_keyframe(10, 0.0);
  const Id b = awaiting_keyframe(20, 0.1);
  const auto point_of = [&](Id keyframe, int keypoint) {
    MapPoint p;
    p.first_keyframe = keyframe;
    const Id id = map.add_point(p);
    map.add_observation(id, keyframe, keypoint);
    return id;
  };
  const Id old_point = point_of(old_keyframe, 0);
  const Id person = point_of(a, 0), wall = point_of(a, 1), later = point_of(b, 1);
  EXPECT_TRUE(map.usable_for_tracking(old_point));
  EXPECT_FALSE(map.usable_for_tracking(person));
  EXPECT_FALSE(map.usable_for_tracking(wall));
  EXPECT_FALSE(map.usable_for_tracking(later));
  cv::Mat mask = cv::Mat::zeros(64, 64, CV_8UC1);
  mask(cv::Rect(5, 5, 15, 15)).setTo(255);
  EXPECT_EQ(map.mark_dynamic(a, mask), 1u);  // a's own segmentation: the person point goes ...
  EXPECT_EQ(map.point(person), nullptr);
  EXPECT_TRUE(map.usable_for_tracking(wall));  // ... and the rest is used
  EXPECT_FALSE(map.usable_for_tracking(later));
  EXPECT_EQ(map.release_awaiting(20), 0u);  // frame 20's own segmentation is not "newer" than b
  EXPECT_FALSE(map.usable_for_tracking(later));
  EXPECT_TRUE(map.has_awaiting());
  EXPECT_EQ(map.release_awaiting(25), 1u);  // frame 25 segmented: b's own will not come
  EXPECT_TRUE(map.usable_for_tracking(later));
  EXPECT_FALSE(map.has_awaiting());
  EXPECT_FALSE(map.usable_for_tracking(kNoId));
}

// The descriptor is the most central of the views' descriptors; it is chosen again when the views
// change (an observation added or removed) and kept when only the position moves, while the
// normal and distances follow the position every time.
TEST(Map, PointStatisticsFollowThePositionAndTheDescriptorFollowsTheViews) {
  Map map;
  const std::vector<double> scales{1.0, 1.2, 1.44};
  std::vector<Id> keyframes;
  for (int n = 0; n < 4; ++n) {
    KeyFrame k = keyframe_with(1, 0.1 * n);
    // Keyframes 0-2 see the point with one bit pattern each; keyframe 3 with a mixture that is
    // closer to each of them than they are to each other.
    const unsigned char bytes[4] = {0x0F, 0xF0, 0x3C, 0x1E};
    k.features.descriptors.setTo(bytes[n]);
    keyframes.push_back(map.add_keyframe(std::move(k)));
  }
  MapPoint point;
  point.position = {0.0, 0.0, 2.0};
  const Id p = map.add_point(std::move(point));
  for (int n = 0; n < 3; ++n) map.add_observation(p, keyframes[static_cast<std::size_t>(n)], 0);
  map.update_point_statistics(p, scales);
  const auto descriptor_of = [&](Id keyframe) { return map.keyframe(keyframe)->features.descriptors.ptr(0); };
  const auto expected = [&](const std::vector<Id>& views) {
    std::vector<const unsigned char*> descriptors;
    for (Id k : views) descriptors.push_back(descriptor_of(k));
    return Map::central_descriptor(descriptors);
  };
  const auto same = [](const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_HAMMING) == 0; };
  EXPECT_TRUE(same(map.point(p)->descriptor, expected({keyframes[0], keyframes[1], keyframes[2]})));
  const double distance_before = map.point(p)->reference_distance;

  map.point(p)->position = {0.0, 0.0, 3.0};  // moved (bundle adjustment), same views
  map.update_point_statistics(p, scales);
  EXPECT_NEAR(map.point(p)->reference_distance, 3.0, 1e-12);
  EXPECT_NE(map.point(p)->reference_distance, distance_before);
  EXPECT_TRUE(same(map.point(p)->descriptor, expected({keyframes[0], keyframes[1], keyframes[2]})));

  map.add_observation(p, keyframes[3], 0);  // a new view: the descriptor is chosen again
  map.update_point_statistics(p, scales);
  EXPECT_TRUE(same(map.point(p)->descriptor, expected(keyframes)));
  EXPECT_TRUE(same(map.point(p)->descriptor, map.keyframe(keyframes[3])->features.descriptors.row(0)));
  map.erase_keyframe(keyframes[3]);  // and a lost one
  map.update_point_statistics(p, scales);
  EXPECT_TRUE(same(map.point(p)->descriptor, expected({keyframes[0], keyframes[1], keyframes[2]})));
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
