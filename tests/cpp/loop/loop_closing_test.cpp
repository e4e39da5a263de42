// Loop correction and global BA on a synthetic revisit: keyframe `a` saw the world at its true
// pose; keyframes `b` and `b2` came back to the same place with drifted poses and mapped their own
// (duplicate) points in the drifted frame. The verified loop between b and a must bring the window
// back, fuse the duplicates into a's points and join the two sides.
#include <gtest/gtest.h>

#include <atomic>

#include "loop/global_ba.h"
#include "loop/loop_closer.h"
#include "support/synthetic_world.h"

namespace sp {
namespace {

using testing::camera_pose;
using testing::rotation_error_deg;
using testing::SyntheticWorld;
using testing::translation_error;

const std::vector<double> kScales{1.0, 1.2, 1.44, 1.728};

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

  // A keyframe at the estimated pose; its features observe the points in `points` (by world point)
  // and make new ones, placed from the measured depth in the estimated frame.
  Id add(std::size_t index, const SE3& truth, const SE3& estimate, std::map<int, Id>& points) {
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
        p.position = estimate.inverse() * SyntheticWorld::camera().unproject_undistorted(frame.features.undistorted[f],
                                                                                         frame.depth.depth[f]);
        p.first_keyframe = id;
        it = points.emplace(seen[f], map.add_point(std::move(p))).first;
      }
      map.add_observation(it->second, id, static_cast<int>(f));
    }
    for (const auto& [world_point, point] : points) map.update_point_statistics(point, kScales);
    return id;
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

}  // namespace
}  // namespace sp
