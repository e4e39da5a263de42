// The tracker on synthetic frames with exact projections and depth: initialisation, the motion
// model, the reference-keyframe fallback, the lost -> new map transitions and the keyframe rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <iterator>
#include <map>
#include <set>

#include "support/synthetic_world.h"
#include "tracking/tracker.h"

namespace sp {
namespace {

using testing::camera_pose;
using testing::rotation_error_deg;
using testing::SyntheticWorld;
using testing::translation_error;

const std::vector<double> kScales{1.0, 1.2, 1.44, 1.728};
constexpr double kCloseDepth = 10.0;         // every synthetic point is close (RGB-D: the sensor range)
constexpr double kPositionTolerance = 1e-3;  // [m] exact projections: sub-millimetre poses
constexpr double kRotationTolerance = 0.05;  // [deg]

Tracker make_tracker(const TrackingOptions& options = {}) {
  return Tracker(options, PlaceOptions{}, nullptr, SyntheticWorld::model(), SyntheticWorld::camera(), kCloseDepth,
                 kScales);
}

void expect_follows_a_constant_velocity_path(const TrackingOptions& options) {
  const SyntheticWorld world(800);
  Tracker tracker = make_tracker(options);
  Atlas atlas;
  for (std::size_t i = 0; i < 25; ++i) {
    const SE3 truth = camera_pose({0.02 * static_cast<double>(i), 0.0, 0.0}, 0.004 * static_cast<double>(i));
    const TrackingFrame frame = world.frame(i, truth);
    const std::size_t features = frame.features.size();
    const TrackResult result = tracker.track(frame, atlas);
    ASSERT_EQ(result.state, TrackingState::Ok) << "frame " << i;
    if (i == 0) {
      // The map starts at the first frame's pose: a keyframe with a point for every feature.
      EXPECT_NE(result.new_keyframe, kNoId);
      EXPECT_EQ(atlas.active().points().size(), features);
      continue;
    }
    // The map's frame is the first camera's; the truth at frame 0 is the identity too.
    EXPECT_LT(translation_error(result.T_cw, truth), kPositionTolerance) << "frame " << i;
    EXPECT_LT(rotation_error_deg(result.T_cw, truth), kRotationTolerance) << "frame " << i;
    EXPECT_GT(result.inliers, 300u);
  }
  EXPECT_EQ(atlas.size(), 1u);
}

TEST(Tracker, InitialisesOnTheFirstFrameAndFollowsAConstantVelocityPath) {
  expect_follows_a_constant_velocity_path(TrackingOptions{});
}

// The handheld candidates (rotation-consistent motion-model matches, a constant-velocity prior,
// the model timed by stamps) keep an exact path exact: on it the prediction is the truth.
TEST(Tracker, FollowsTheSamePathWithTheRotationCheckThePriorAndStampTiming) {
  TrackingOptions options;
  options.motion_rotation_check = true;
  options.motion_prior_rotation_deg = 2.0;
  options.motion_prior_translation_m = 0.01;
  options.motion_model_by_stamps = true;
  expect_follows_a_constant_velocity_path(options);
}

// A sudden turn the constant-velocity prediction cannot follow (tens of pixels off): tracking
// matches the reference keyframe's points by descriptor instead and stays accurate.
TEST(Tracker, FallsBackToTheReferenceKeyframeWhenTheMotionModelIsWrong) {
  const SyntheticWorld world(800);
  Tracker tracker = make_tracker();
  Atlas atlas;
  std::size_t i = 0;
  for (; i < 6; ++i)
    ASSERT_EQ(tracker.track(world.frame(i, camera_pose({0.03 * i, 0, 0}, 0.0)), atlas).state, TrackingState::Ok);
  // The camera stops and turns 6 degrees the other way: the prediction is ~0.03 m and ~55 px off.
  const SE3 turned = camera_pose({0.03 * 5, 0, 0}, -0.105);
  const TrackResult result = tracker.track(world.frame(i, turned), atlas);
  ASSERT_EQ(result.state, TrackingState::Ok);
  EXPECT_LT(translation_error(result.T_cw, turned), kPositionTolerance);
  EXPECT_LT(rotation_error_deg(result.T_cw, turned), kRotationTolerance);
}

// The frame with only the features of the world points `keep` accepts (as if the others had not
// been detected: blur, occlusion); those `misplace` accepts get half their depth (outliers: at
// most 6 m away, a point then lies >= 6 px off in the virtual right image).
TrackingFrame with_features_of(
    const SyntheticWorld& world, std::size_t index, const SE3& T_cw, const std::function<bool(int)>& keep,
    const std::function<bool(int)>& misplace = [](int) { return false; }) {
  constexpr float kDepthFactor = 0.5f;
  std::vector<int> visible;
  const TrackingFrame full = world.frame(index, T_cw, &visible);
  TrackingFrame frame = full;
  frame.features.keypoints.clear();
  frame.features.undistorted.clear();
  frame.depth.depth.clear();
  frame.depth.right_u.clear();
  std::vector<int> rows;
  for (std::size_t r = 0; r < visible.size(); ++r) {
    if (!keep(visible[r])) continue;
    frame.features.keypoints.push_back(full.features.keypoints[r]);
    frame.features.undistorted.push_back(full.features.undistorted[r]);
    const float depth = full.depth.depth[r] * (misplace(visible[r]) ? kDepthFactor : 1.0f);
    frame.depth.depth.push_back(depth);
    frame.depth.right_u.push_back(static_cast<float>(full.features.keypoints[r].pt.x -
                                                     SyntheticWorld::kFocal * SyntheticWorld::kBaseline / depth));
    rows.push_back(static_cast<int>(r));
  }
  frame.features.descriptors = cv::Mat(static_cast<int>(rows.size()), full.features.descriptors.cols, CV_8UC1);
  for (std::size_t r = 0; r < rows.size(); ++r)
    full.features.descriptors.row(rows[r]).copyTo(frame.features.descriptors.row(static_cast<int>(r)));
  return frame;
}

// The first pose estimate's inlier gate (tracking.min_initial_inliers): the last frame saw only
// the even-numbered points; the next sees the odd ones and 25 even ones, 12 of them with a wrong
// depth, so the motion model finds 25 matches (enough: min_motion_matches is 20) and 13 inliers.
// Gated at 10 that pose goes straight on to the local map, which finds the odd points from the
// keyframe; gated at min_motion_matches (the default) the reference keyframe is matched first.
// Either way the pose is exact.
TEST(Tracker, AMotionModelPoseWithFewInliersGoesOnToTheLocalMapWhenTheGateAllowsIt) {
  const SyntheticWorld world(800);
  constexpr int kEvenSeen = 25, kEvenMisplaced = 12;  // inliers 13: between the two gates
  for (const int gate : {0, 10}) {
    TrackingOptions options;
    options.min_initial_inliers = gate;
    options.keyframe_max_frames = 100;  // no keyframe from the partial frames
    Tracker tracker = make_tracker(options);
    Atlas atlas;
    std::size_t i = 0;
    const auto pose = [](std::size_t k) { return camera_pose({0.01 * static_cast<double>(k), 0, 0}, 0.0); };
    for (; i < 4; ++i) ASSERT_EQ(tracker.track(world.frame(i, pose(i)), atlas).state, TrackingState::Ok);
    const auto even = [](int point) { return point % 2 == 0; };
    ASSERT_EQ(tracker.track(with_features_of(world, i, pose(i), even), atlas).state, TrackingState::Ok);
    ++i;
    int even_kept = 0, even_misplaced = 0;
    const auto odd_and_a_few_even = [&](int point) { return !even(point) || even_kept++ < kEvenSeen; };
    const auto misplaced = [&](int point) { return even(point) && even_misplaced++ < kEvenMisplaced; };
    const TrackResult result = tracker.track(with_features_of(world, i, pose(i), odd_and_a_few_even, misplaced), atlas);
    ASSERT_EQ(result.state, TrackingState::Ok) << "gate " << gate;
    EXPECT_LT(translation_error(result.T_cw, pose(i)), kPositionTolerance) << "gate " << gate;
    EXPECT_LT(rotation_error_deg(result.T_cw, pose(i)), kRotationTolerance) << "gate " << gate;
    EXPECT_GT(result.inliers, 200u) << "gate " << gate;  // the odd points, from the local map
    if (gate == 10) {
      EXPECT_EQ(result.times.reference_ms, 0.0) << "the motion model's pose was enough";
    } else {
      EXPECT_GT(result.times.reference_ms, 0.0) << "below min_motion_matches: the reference keyframe is tried";
    }
  }
}

// No features: recently lost for lost_after_frames frames, then lost; the next frame starts a new
// map, which initialises on the next good frame at the identity.
TEST(Tracker, LosesTrackThenStartsANewMap) {
  const SyntheticWorld world(600);
  TrackingOptions options;
  options.lost_after_frames = 3;
  Tracker tracker = make_tracker(options);
  Atlas atlas;
  ASSERT_EQ(tracker.track(world.frame(0, SE3::Identity()), atlas).state, TrackingState::Ok);
  ASSERT_EQ(tracker.track(world.frame(1, SE3::Identity()), atlas).state, TrackingState::Ok);
  const TrackingFrame empty = world.frame(2, camera_pose({0, 0, -100.0}, M_PI));  // sees nothing
  ASSERT_EQ(empty.features.size(), 0u);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(tracker.track(empty, atlas).state, TrackingState::RecentlyLost);
  EXPECT_EQ(tracker.track(empty, atlas).state, TrackingState::Lost);
  EXPECT_EQ(atlas.size(), 1u);
  const TrackResult restart = tracker.track(world.frame(10, camera_pose({0.5, 0, 0}, 0.0)), atlas);
  EXPECT_TRUE(restart.new_map);
  EXPECT_EQ(restart.state, TrackingState::Ok);  // initialised at once: the frame has depth
  EXPECT_EQ(atlas.size(), 2u);
  EXPECT_NE(restart.new_keyframe, kNoId);
  EXPECT_TRUE(restart.T_cw.isApprox(SE3::Identity()));  // a new map starts at its first frame
}

// The content rule alone (keyframe_max_frames out of reach): a still camera makes no keyframe; one
// that slides along a wide wall makes one once it tracks fewer than keyframe_close_tracked close
// points while more than keyframe_close_untracked new ones are in view (the rule of a map with one
// keyframe, whose points have one observation each).
TEST(Tracker, MakesAKeyframeWhenTheViewMovesOnToNewPoints) {
  const SyntheticWorld world(3000, 12.0);
  TrackingOptions options;
  options.keyframe_max_frames = 1000;
  Tracker tracker = make_tracker(options);
  Atlas atlas;
  ASSERT_NE(tracker.track(world.frame(0, SE3::Identity()), atlas).new_keyframe, kNoId);
  for (std::size_t i = 1; i < 10; ++i)
    EXPECT_EQ(tracker.track(world.frame(i, SE3::Identity()), atlas).new_keyframe, kNoId);
  std::size_t frame_of_keyframe = 0;
  for (std::size_t i = 10; i < 200 && frame_of_keyframe == 0; ++i) {
    const TrackResult result = tracker.track(world.frame(i, camera_pose({0.05 * (i - 9), 0, 0}, 0.0)), atlas);
    ASSERT_EQ(result.state, TrackingState::Ok);
    if (result.new_keyframe != kNoId) frame_of_keyframe = i;
  }
  ASSERT_GT(frame_of_keyframe, 10u);
  EXPECT_EQ(atlas.active().keyframes().size(), 2u);
  // Threaded mode: no keyframe while keyframe_max_queued wait for local mapping.
  TrackingFrame busy = world.frame(100, camera_pose({3.0, 0, 0}, 0.0));
  busy.mapping_queue = static_cast<std::size_t>(options.keyframe_max_queued);
  EXPECT_EQ(tracker.track(busy, atlas).new_keyframe, kNoId);
}

// tracking.keyframe_min_coverage: a camera turning on the spot leaves the mapped part of the view;
// with the coverage rule its keyframe comes while the tracked points still span most of the image,
// earlier than the count rules alone make it.
TEST(Tracker, MakesAKeyframeEarlierInATurnWhenTrackedPointsCoverTooLittleOfTheView) {
  const SyntheticWorld world(3000, 12.0);
  const auto first_keyframe = [&](double min_coverage) {
    TrackingOptions options;
    options.keyframe_max_frames = 1000;
    options.keyframe_min_coverage = min_coverage;
    Tracker tracker = make_tracker(options);
    Atlas atlas;
    EXPECT_NE(tracker.track(world.frame(0, SE3::Identity()), atlas).new_keyframe, kNoId);
    for (std::size_t i = 1; i < 200; ++i) {
      const TrackResult result = tracker.track(world.frame(i, camera_pose({0, 0, 0}, 0.01 * i)), atlas);
      EXPECT_EQ(result.state, TrackingState::Ok) << "frame " << i;
      if (result.new_keyframe != kNoId) return i;
    }
    return std::size_t{0};
  };
  const std::size_t by_count = first_keyframe(0.0), by_coverage = first_keyframe(0.9);
  ASSERT_GT(by_count, 1u);
  ASSERT_GT(by_coverage, 1u);
  EXPECT_LT(by_coverage, by_count);
}

// The local map's cap (tracking.local_map_keyframes): a camera sliding along a wide wall leaves a
// row of keyframes; for the points of one keyframe the local map is the keyframes seeing most of
// them, strongest first, and the cap cuts the weakest; with no cap every voter and neighbour is in.
// Tracking with a cap stays exact.
TEST(Tracker, CapsTheLocalMapAtTheKeyframesSeeingMostMatchedPoints) {
  const SyntheticWorld world(3000, 12.0);
  TrackingOptions options;
  options.keyframe_max_frames = 2;
  Tracker tracker = make_tracker(options);
  Atlas atlas;
  for (std::size_t i = 0; i < 30; ++i)
    ASSERT_EQ(tracker.track(world.frame(i, camera_pose({0.05 * i, 0, 0}, 0.0)), atlas).state, TrackingState::Ok);
  const Map& map = atlas.active();
  ASSERT_GE(map.keyframes().size(), 10u);
  const Id middle = std::next(map.keyframes().begin(), static_cast<long>(map.keyframes().size() / 2))->first;
  const std::vector<Id>& matched = map.keyframe(middle)->points;
  std::map<Id, int> votes;
  for (Id id : matched) {
    if (const MapPoint* p = id == kNoId ? nullptr : map.point(id))
      for (const auto& observation : p->observations) ++votes[observation.first];
  }
  std::vector<std::pair<int, Id>> ranked;
  for (const auto& [keyframe, count] : votes) ranked.emplace_back(-count, keyframe);
  std::sort(ranked.begin(), ranked.end());
  ASSERT_GT(ranked.size(), 4u);
  ASSERT_EQ(ranked.front().second, middle);  // it sees all of its own points

  const std::set<Id> uncapped = tracker.local_keyframes(map, matched);
  for (const auto& [count, keyframe] : ranked) EXPECT_TRUE(uncapped.count(keyframe));
  for (std::size_t cap : {1u, 3u}) {
    TrackingOptions capped_options = options;
    capped_options.local_map_keyframes = static_cast<int>(cap);
    const std::set<Id> capped = make_tracker(capped_options).local_keyframes(map, matched);
    std::set<Id> strongest;
    for (std::size_t n = 0; n < cap; ++n) strongest.insert(ranked[n].second);
    EXPECT_EQ(capped, strongest) << "cap " << cap;
  }

  TrackingOptions capped_options = options;
  capped_options.local_map_keyframes = 3;
  Tracker capped = make_tracker(capped_options);
  Atlas capped_atlas;
  for (std::size_t i = 0; i < 30; ++i) {
    const SE3 truth = camera_pose({0.05 * i, 0, 0}, 0.0);
    const TrackResult result = capped.track(world.frame(i, truth), capped_atlas);
    ASSERT_EQ(result.state, TrackingState::Ok) << "frame " << i;
    EXPECT_LE(result.times.local_keyframes, 3u);
    EXPECT_LT(translation_error(result.T_cw, truth), kPositionTolerance) << "frame " << i;
  }
}

}  // namespace
}  // namespace sp
