// Loop correction and global BA on a synthetic revisit: keyframe `a` saw the world at its true
// pose; keyframes `b` and `b2` came back to the same place with drifted poses and mapped their own
// (duplicate) points in the drifted frame. The verified loop between b and a must bring the window
// back, fuse the duplicates into a's points and join the two sides.
#include <gtest/gtest.h>

#include <atomic>

#include "loop/global_ba.h"
#include "loop/loop_closer.h"
#include "loop/map_merger.h"
#include "support/synthetic_world.h"

namespace sp {
namespace {

using testing::camera_pose;
using testing::rotation_error_deg;
using testing::SyntheticWorld;
using testing::translation_error;

const std::vector<double> kScales{1.0, 1.2, 1.44, 1.728};

// A keyframe of `map` at the estimated pose; its features observe the points in `points` (by world
// point) and make new ones, placed from the measured depth in the estimated frame.
Id add_seen(const SyntheticWorld& world, Map& map, std::size_t index, const SE3& truth, const SE3& estimate,
            std::map<int, Id>& points) {
  std::vector<int> seen;
  const TrackingFrame frame = world.frame(index, truth, &seen);
  KeyFrame kf;
  kf.frame_index = index;
  kf.T_cw = estimate;
  kf.features = frame.features;
  kf.depth = frame.depth;
  const Id id = map.add_keyframe(std::move(kf));
  for (std::size_t f = 0; f < seen.size(); ++f) {
    auto it = points.find(seen[f]);
    if (it == points.end()) {
      MapPoint p;
      p.position = estimate.inverse() *
                   SyntheticWorld::camera().unproject_undistorted(frame.features.undistorted[f], frame.depth.depth[f]);
      p.first_keyframe = id;
      it = points.emplace(seen[f], map.add_point(std::move(p))).first;
    }
    map.add_observation(it->second, id, static_cast<int>(f));
  }
  for (const auto& [world_point, point] : points) map.update_point_statistics(point, kScales);
  return id;
}

struct Revisit {
  SyntheticWorld world{600};
  Map map;
  SE3 drift = SE3::Identity();  // T_cw_estimated = T_cw_true * drift
  Id a = kNoId, b = kNoId, b2 = kNoId;
  SE3 truth_b = camera_pose({0.1, 0.0, 0.0}, 0.05), truth_b2 = camera_pose({0.25, 0.0, 0.0}, 0.1);
  std::map<int, Id> points_b;  // world point -> the revisit's duplicate map point

  Revisit() {
    drift.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    drift.translation() = Eigen::Vector3d(0.2, -0.05, 0.1);
    std::map<int, Id> points_a;
    a = add(0, SE3::Identity(), SE3::Identity(), points_a);
    b = add(100, truth_b, truth_b * drift, points_b);
    b2 = add(105, truth_b2, truth_b2 * drift, points_b);
    map.keyframe(b2)->parent = b;
    map.keyframe(b)->parent = a;  // the spanning tree runs along the (drifted) path
    for (Id k : {a, b, b2}) map.update_connections(k);
  }

  Id add(std::size_t index, const SE3& truth, const SE3& estimate, std::map<int, Id>& points) {
    return add_seen(world, map, index, truth, estimate, points);
  }

  LoopMatch loop() const {
    LoopMatch match;
    match.keyframe = b;
    match.candidate = a;
    match.T_kc = truth_b;  // a is at the identity
    return match;
  }
};

TEST(LoopCloser, CorrectsTheWindowFusesTheDuplicatesAndJoinsBothSides) {
  Revisit scene;
  ASSERT_GT(translation_error(scene.map.keyframe(scene.b)->T_cw, scene.truth_b), 0.1);
  ASSERT_EQ(scene.map.keyframe(scene.a)->covisible.count(scene.b), 0u);
  const std::size_t points_before = scene.map.points().size();
  const LoopCloser closer(LoopOptions{}, SyntheticWorld::camera(), kScales);
  const LoopCorrection correction = closer.correct(scene.loop(), scene.map);

  EXPECT_EQ(correction.window, 2u);  // b and its covisible neighbour b2
  const double moved =
      ((scene.truth_b * scene.drift).inverse().translation() - scene.truth_b.inverse().translation()).norm();
  EXPECT_NEAR(correction.translation_m, moved, 1e-9);
  for (const auto& [id, truth] : {std::pair{scene.b, scene.truth_b}, std::pair{scene.b2, scene.truth_b2}}) {
    EXPECT_LT(translation_error(scene.map.keyframe(id)->T_cw, truth), 1e-6) << "keyframe " << id;
    EXPECT_LT(rotation_error_deg(scene.map.keyframe(id)->T_cw, truth), 1e-4) << "keyframe " << id;
  }
  EXPECT_TRUE(scene.map.keyframe(scene.a)->T_cw.isApprox(SE3::Identity()));  // the candidate is fixed
  // The duplicates of what a sees are now a's points; b and a share them.
  EXPECT_GT(correction.fused + correction.new_observations, 100u);
  EXPECT_LT(scene.map.points().size(), points_before - 100);
  EXPECT_GE(scene.map.keyframe(scene.a)->covisible.count(scene.b), 1u);
  EXPECT_EQ(scene.map.keyframe(scene.b)->loop_edges, std::set<Id>{scene.a});
  EXPECT_EQ(scene.map.keyframe(scene.a)->loop_edges, std::set<Id>{scene.b});
  EXPECT_EQ(scene.map.corrections(), 1u);
  // Every point the revisit kept is back at its true place.
  for (const auto& [world_point, id] : scene.points_b) {
    if (const MapPoint* p = scene.map.point(id)) {
      EXPECT_LT((p->position - scene.world.points[static_cast<std::size_t>(world_point)]).norm(), 1e-6);
    }
  }
}

TEST(GlobalBundleAdjuster, RefinesEveryKeyframeAndAnAbortLeavesTheMapAlone) {
  Revisit scene;
  const LoopCloser closer(LoopOptions{}, SyntheticWorld::camera(), kScales);
  closer.correct(scene.loop(), scene.map);
  SE3 nudge = SE3::Identity();
  nudge.translation() = Eigen::Vector3d(0.01, 0.005, -0.01);
  scene.map.keyframe(scene.b2)->T_cw = nudge * scene.truth_b2;
  const GlobalBundleAdjuster adjuster(LoopOptions{}, SyntheticWorld::model(), kScales);

  std::atomic<bool> abort{true};
  const GlobalBaReport aborted = adjuster.run(scene.map, &abort);
  EXPECT_FALSE(aborted.applied);
  EXPECT_TRUE(scene.map.keyframe(scene.b2)->T_cw.isApprox(nudge * scene.truth_b2));
  EXPECT_EQ(scene.map.corrections(), 1u);

  const GlobalBaReport report = adjuster.run(scene.map, nullptr);
  ASSERT_TRUE(report.applied);
  EXPECT_EQ(report.keyframes, 3u);
  EXPECT_EQ(report.propagated, 0u);
  EXPECT_LT(translation_error(scene.map.keyframe(scene.b2)->T_cw, scene.truth_b2), 1e-4);
  EXPECT_TRUE(scene.map.keyframe(scene.a)->T_cw.isApprox(SE3::Identity()));  // the gauge
  EXPECT_EQ(scene.map.corrections(), 2u);
}

// Two maps of one place: the older map B saw it from a and a2 in the true frame; the newer map A
// (started after a loss) saw it from b and b2 in a frame of its own, x_A = T_A x_true, with its own
// (duplicate) points. The verified merge between b and a must weld them into one map.
struct TwoMaps {
  SyntheticWorld world{600};
  Map older, newer;
  SE3 T_A = SE3::Identity();
  Id a = kNoId, a2 = kNoId, b = kNoId, b2 = kNoId;
  SE3 truth_a2 = camera_pose({-0.1, 0.0, 0.0}, -0.04);
  SE3 truth_b = camera_pose({0.1, 0.0, 0.0}, 0.05), truth_b2 = camera_pose({0.25, 0.0, 0.0}, 0.1);
  std::map<int, Id> points_a, points_b;

  TwoMaps() {
    T_A.linear() = Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
    T_A.translation() = Eigen::Vector3d(3.0, -1.0, 0.5);
    a = add_seen(world, older, 0, SE3::Identity(), SE3::Identity(), points_a);
    a2 = add_seen(world, older, 5, truth_a2, truth_a2, points_a);
    b = add_seen(world, newer, 100, truth_b, truth_b * T_A.inverse(), points_b);
    b2 = add_seen(world, newer, 105, truth_b2, truth_b2 * T_A.inverse(), points_b);
    older.keyframe(a2)->parent = a;
    newer.keyframe(b2)->parent = b;
    for (Id k : {a, a2}) older.update_connections(k);
    for (Id k : {b, b2}) newer.update_connections(k);
  }

  LoopMatch merge_match() const {
    LoopMatch match;
    match.keyframe = b;
    match.candidate = a;
    match.T_kc = truth_b;  // a is at the identity
    return match;
  }
};

TEST(MapMerger, WeldsTheOtherMapInTheOlderMapsFrame) {
  TwoMaps scene;
  const std::size_t points_before = scene.older.points().size() + scene.newer.points().size();
  const MapMerger merger(LoopOptions{}, SyntheticWorld::model(), SyntheticWorld::camera(), kScales);
  const MergeReport report = merger.merge(scene.merge_match(), scene.newer, scene.older, true);

  EXPECT_TRUE(scene.older.keyframes().empty() && scene.older.points().empty());
  EXPECT_EQ(report.keyframes_moved, 2u);
  ASSERT_EQ(scene.newer.keyframes().size(), 4u);
  EXPECT_TRUE(report.moved_into_other);
  EXPECT_NEAR(report.weld.translation_m, scene.T_A.inverse().translation().norm(), 1e-6);
  // The newer map is now in the older map's (true) frame; its ids are unchanged.
  const Id a = report.remap.keyframes.at(scene.a), a2 = report.remap.keyframes.at(scene.a2);
  for (const auto& [id, truth] : {std::pair{scene.b, scene.truth_b}, std::pair{scene.b2, scene.truth_b2},
                                  std::pair{a, SE3::Identity()}, std::pair{a2, scene.truth_a2}}) {
    EXPECT_LT(translation_error(scene.newer.keyframe(id)->T_cw, truth), 1e-6) << "keyframe " << id;
    EXPECT_LT(rotation_error_deg(scene.newer.keyframe(id)->T_cw, truth), 1e-4) << "keyframe " << id;
  }
  // Duplicates fused: the two sides share points and a loop edge; one spanning tree.
  EXPECT_GT(report.weld.fused + report.weld.new_observations, 100u);
  EXPECT_LT(scene.newer.points().size(), points_before - 100);
  EXPECT_GE(scene.newer.keyframe(scene.b)->covisible.count(a), 1u);
  EXPECT_EQ(scene.newer.keyframe(scene.b)->loop_edges, std::set<Id>{a});
  for (Id id : {a, a2, scene.b2}) EXPECT_EQ(scene.newer.tree_root(id), scene.b);
  EXPECT_EQ(report.welding_keyframes, 4u);
  EXPECT_GE(scene.newer.corrections(), 1u);
  // Every point the newer map kept is at its true place (to the welding BA's noise).
  for (const auto& [world_point, id] : scene.points_b) {
    if (const MapPoint* p = scene.newer.point(id)) {
      EXPECT_LT((p->position - scene.world.points[static_cast<std::size_t>(world_point)]).norm(), 1e-4);
    }
  }
}

TEST(MapMerger, KeepsTheKeyframesMapFrameWhenTheOtherMapIsNewer) {
  TwoMaps scene;
  const MapMerger merger(LoopOptions{}, SyntheticWorld::model(), SyntheticWorld::camera(), kScales);
  const MergeReport report = merger.merge(scene.merge_match(), scene.newer, scene.older, false);
  EXPECT_FALSE(report.moved_into_other);
  const Id a = report.remap.keyframes.at(scene.a);
  // Everything in A's frame: b where it was, a at its true pose seen from A's frame.
  EXPECT_LT(translation_error(scene.newer.keyframe(scene.b)->T_cw, scene.truth_b * scene.T_A.inverse()), 1e-6);
  EXPECT_LT(translation_error(scene.newer.keyframe(a)->T_cw, scene.T_A.inverse()), 1e-6);
  for (const auto& [world_point, id] : scene.points_a) {
    if (const MapPoint* p = scene.newer.point(report.remap.points.count(id) ? report.remap.points.at(id) : kNoId)) {
      EXPECT_LT((p->position - scene.T_A * scene.world.points[static_cast<std::size_t>(world_point)]).norm(), 1e-4);
    }
  }
}

}  // namespace
}  // namespace sp
