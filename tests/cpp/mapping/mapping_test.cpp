#include <gtest/gtest.h>

#include <random>

#include "mapping/ba_problem.h"
#include "mapping/local_mapper.h"
#include "support/synthetic_world.h"

namespace sp {
namespace {

constexpr int kPoints = 120;
const PinholeOptions kIntrinsics{500.0, 500.0, 320.0, 240.0, 0, 0, 0, 0, 0};

// Whether keyframe k observes point i.
using Observes = bool (*)(int k, int i, int keyframes);

bool everyone(int, int, int) { return true; }

// Keyframes at x = 0, 0.05, ... looking down +z, seeing the same points (those `observes` gives
// them; every keyframe has a keypoint at each point's projection) on the same level.
void fill_redundant_map(Map& map, int keyframes, const std::vector<double>& scales, Observes observes = everyone) {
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
    // A keypoint of a point the keyframe does not observe gets a descriptor of its own (random),
    // so triangulation and fusion find nothing to add for it.
    for (int i = 0; i < kPoints; ++i) {
      if (!observes(k, i, keyframes)) descriptor_rng.fill(kf.features.descriptors.row(i), cv::RNG::UNIFORM, 0, 256);
    }
    kf.depth.depth.assign(kPoints, DepthMeasurements::kNone);
    kf.depth.right_u.assign(kPoints, DepthMeasurements::kNone);
    map.add_keyframe(std::move(kf));
  }
  for (int i = 0; i < kPoints; ++i) {
    MapPoint p;
    p.position = points[static_cast<std::size_t>(i)];
    p.first_keyframe = 0;
    const Id id = map.add_point(std::move(p));
    for (int k = 0; k < keyframes; ++k) {
      if (observes(k, i, keyframes)) map.add_observation(id, k, i);
    }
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

// Seven keyframes: the first half of the points is seen by keyframes 0-3, the second half by 3-6.
// Keyframe 3 is redundant point by point (every point it sees has three other observers) but it is
// the only keyframe sharing points with both sides.
bool halves_joined_by_keyframe_3(int k, int i, int) { return i < kPoints / 2 ? k <= 3 : k >= 3; }

TEST(LocalMapper, KeepsARedundantKeyframeThatIsTheOnlyLinkBetweenItsNeighbours) {
  const std::vector<double> scales{1.0, 1.2, 1.44};
  Map map;
  fill_redundant_map(map, 7, scales, halves_joined_by_keyframe_3);
  ASSERT_FALSE(map.neighbours_linked_without(3, Map::kCovisibilityEdge));
  EXPECT_TRUE(map.neighbours_linked_without(4, Map::kCovisibilityEdge));
  const PinholeCamera camera(kIntrinsics, 640, 480);
  LocalMapper mapper(MappingOptions{}, ProjectionModel{500, 500, 320, 240, 40}, camera, scales);
  const MappingStats stats = mapper.process(6, map);
  EXPECT_NE(map.keyframe(3), nullptr);
  EXPECT_GE(stats.culled_keyframes, 1u);  // keyframes 4 and 5 are redundant and not bridges
  EXPECT_EQ(map.keyframe(4) == nullptr || map.keyframe(5) == nullptr, true);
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

// ---- local mapping on synthetic two-keyframe maps with known truth --------------------------------

using testing::SyntheticWorld;

const std::vector<double> kWorldScales{1.0, 1.2, 1.44, 1.728};

// A keyframe of the synthetic world at T_cw; `visible` gets the world point of each feature.
Id add_world_keyframe(Map& map, const SyntheticWorld& world, std::size_t index, const SE3& T_cw,
                      std::vector<int>& visible) {
  const TrackingFrame frame = world.frame(index, T_cw, &visible);
  KeyFrame kf;
  kf.frame_index = index;
  kf.T_cw = T_cw;
  kf.features = frame.features;
  kf.depth = frame.depth;
  kf.points.assign(frame.features.size(), kNoId);
  return map.add_keyframe(std::move(kf));
}

// Feature index of world point `point` in a keyframe (-1: not seen).
int feature_of(const std::vector<int>& visible, int point) {
  const auto it = std::find(visible.begin(), visible.end(), point);
  return it == visible.end() ? -1 : static_cast<int>(it - visible.begin());
}

struct TwoKeyframes {
  SyntheticWorld world{700};
  Map map;
  std::vector<int> seen0, seen1;
  Id k0 = kNoId, k1 = kNoId;
  std::vector<Id> shared;  // map points seen by both, one per world point in `shared_world`
  std::vector<int> shared_world;

  // Keyframes at x = 0 and x = baseline; every `share_every`-th point seen by both is a map point
  // of both (so they are covisible); the others have no map point.
  TwoKeyframes(double baseline, int share_every) {
    k0 = add_world_keyframe(map, world, 0, SE3::Identity(), seen0);
    k1 = add_world_keyframe(map, world, 10, testing::camera_pose({baseline, 0, 0}, 0.0), seen1);
    for (std::size_t f = 0; f < seen0.size(); f += static_cast<std::size_t>(share_every)) {
      const int j = feature_of(seen1, seen0[f]);
      if (j < 0) continue;
      MapPoint p;
      p.position = world.points[static_cast<std::size_t>(seen0[f])];
      p.first_keyframe = k0;
      const Id id = map.add_point(std::move(p));
      map.add_observation(id, k0, static_cast<int>(f));
      map.add_observation(id, k1, j);
      map.update_point_statistics(id, kWorldScales);
      shared.push_back(id);
      shared_world.push_back(seen0[f]);
    }
    map.update_connections(k0);
    map.update_connections(k1);
  }
  LocalMapper mapper() const {
    return LocalMapper(MappingOptions{}, SyntheticWorld::model(), SyntheticWorld::camera(), kWorldScales);
  }
  // Drops the depth of the features without a map point: only triangulation can place them.
  void forget_depth() {
    for (Id k : {k0, k1}) {
      KeyFrame* kf = map.keyframe(k);
      for (std::size_t i = 0; i < kf->points.size(); ++i) {
        if (kf->points[i] == kNoId) kf->depth.depth[i] = kf->depth.right_u[i] = DepthMeasurements::kNone;
      }
    }
  }
};

// Exact projections from two views 0.4 m apart: the features without a map point that both see
// become points at their true position.
TEST(LocalMapper, TriangulatesFeaturesBothKeyframesSeeAtTheirTruePosition) {
  TwoKeyframes scene(0.4, 3);
  scene.forget_depth();
  std::size_t both = 0;
  for (std::size_t f = 0; f < scene.seen1.size(); ++f) {
    both += scene.map.keyframe(scene.k1)->points[f] == kNoId && feature_of(scene.seen0, scene.seen1[f]) >= 0;
  }
  const std::size_t before = scene.map.points().size();
  const MappingStats stats = scene.mapper().process(scene.k1, scene.map);
  EXPECT_GT(stats.new_points, 0.8 * static_cast<double>(both));
  EXPECT_EQ(scene.map.points().size(), before + stats.new_points - stats.culled_points);
  std::size_t checked = 0;
  for (const auto& [id, p] : scene.map.points()) {
    const auto seen = p.observations.find(scene.k1);
    if (seen == p.observations.end()) continue;
    const Eigen::Vector3d truth =
        scene.world.points[static_cast<std::size_t>(scene.seen1[static_cast<std::size_t>(seen->second)])];
    EXPECT_LT((p.position - truth).norm(), 1e-3) << "point " << id;
    ++checked;
  }
  EXPECT_GT(checked, both);
}

// The same world point as two map points (one per keyframe): fusion leaves one, seen by both.
TEST(LocalMapper, FusesDuplicatedPointsIntoOneSeenByBothKeyframes) {
  TwoKeyframes scene(0.1, 4);
  std::vector<int> duplicated;
  for (std::size_t f = 1; f < scene.seen0.size() && duplicated.size() < 30; f += 4) {
    const int j = feature_of(scene.seen1, scene.seen0[f]);
    if (j < 0) continue;
    for (const auto& [keyframe, feature] : {std::pair{scene.k0, static_cast<int>(f)}, std::pair{scene.k1, j}}) {
      MapPoint p;
      p.position = scene.world.points[static_cast<std::size_t>(scene.seen0[f])];
      p.first_keyframe = scene.k0;
      const Id id = scene.map.add_point(std::move(p));
      scene.map.add_observation(id, keyframe, feature);
      scene.map.update_point_statistics(id, kWorldScales);
    }
    duplicated.push_back(scene.seen0[f]);
  }
  ASSERT_EQ(duplicated.size(), 30u);
  const MappingStats stats = scene.mapper().process(scene.k1, scene.map);
  EXPECT_GE(stats.fused, duplicated.size());
  for (int world_point : duplicated) {
    std::size_t copies = 0;
    for (const auto& [id, p] : scene.map.points()) {
      if ((p.position - scene.world.points[static_cast<std::size_t>(world_point)]).norm() > 1e-3) continue;
      ++copies;
      EXPECT_EQ(p.observations.size(), 2u);
    }
    EXPECT_EQ(copies, 1u) << "world point " << world_point;
  }
}

// A recent point tracking rarely finds where it should be (found / visible < min_found_ratio) goes.
TEST(LocalMapper, CullsRecentPointsThatTrackingRarelyFinds) {
  TwoKeyframes scene(0.1, 2);
  MapPoint* weak = scene.map.point(scene.shared.front());
  weak->first_keyframe = scene.k1;  // recent: born at the keyframe being mapped
  weak->visible = 20;
  weak->found = 2;
  MapPoint* strong = scene.map.point(scene.shared.back());
  strong->first_keyframe = scene.k1;
  strong->visible = 20;
  strong->found = 18;
  const MappingStats stats = scene.mapper().process(scene.k1, scene.map);
  EXPECT_GE(stats.culled_points, 1u);
  EXPECT_EQ(scene.map.point(scene.shared.front()), nullptr);
  EXPECT_NE(scene.map.point(scene.shared.back()), nullptr);
}

bool first_two(int k, int, int) { return k < 2; }

// Recent points are judged two keyframes after their birth: seen by keyframes 0 and 1 only, with
// depth in both, they go under the counting rule (3 keyframes) and stay under the weight rule
// (mapping.min_observation_weight 4: two keyframes with depth).
TEST(LocalMapper, KeepsPointsTwoKeyframesSawWithDepthUnderTheWeightRule) {
  const std::vector<double> scales{1.0, 1.2, 1.44};
  const PinholeCamera camera(kIntrinsics, 640, 480);
  const auto surviving = [&](const MappingOptions& options) {
    Map map;
    fill_redundant_map(map, 3, scales, first_two);
    for (Id k = 0; k < 2; ++k) {
      KeyFrame* kf = map.keyframe(k);
      for (int i = 0; i < kPoints; ++i) {
        const Eigen::Vector3d X = kf->T_cw * map.point(i)->position;
        kf->depth.depth[static_cast<std::size_t>(i)] = static_cast<float>(X.z());
        kf->depth.right_u[static_cast<std::size_t>(i)] =
            static_cast<float>(kf->features.undistorted[static_cast<std::size_t>(i)].x() - 40.0 / X.z());
      }
    }
    LocalMapper mapper(options, ProjectionModel{500, 500, 320, 240, 40}, camera, scales);
    mapper.process(0, map);  // the points are born here (recent)
    mapper.process(2, map);  // and judged here
    return map.points().size();
  };
  EXPECT_EQ(surviving(MappingOptions{}), 0u);
  MappingOptions weight;
  weight.min_observation_weight = 4;
  EXPECT_EQ(surviving(weight), static_cast<std::size_t>(kPoints));
}

// Local BA moves a keyframe placed 2 cm and 0.5 deg off back onto its exact observations (the
// map's first keyframe anchors the gauge).
TEST(LocalMapper, LocalBundleAdjustmentRecoversAPerturbedKeyframe) {
  TwoKeyframes scene(0.3, 1);
  const SE3 truth = scene.map.keyframe(scene.k1)->T_cw;
  SE3 nudge = SE3::Identity();
  nudge.linear() = Eigen::AngleAxisd(0.5 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  nudge.translation() = Eigen::Vector3d(0.02, -0.01, 0.01);
  scene.map.keyframe(scene.k1)->T_cw = nudge * truth;
  scene.mapper().process(scene.k1, scene.map);
  const SE3& solved = scene.map.keyframe(scene.k1)->T_cw;
  EXPECT_LT(testing::translation_error(solved, truth), 1e-4);
  EXPECT_LT(testing::rotation_error_deg(solved, truth), 0.01);
  EXPECT_TRUE(scene.map.keyframe(scene.k0)->T_cw.isApprox(SE3::Identity()));
}

// Six keyframes: 4 and 5 (the BA window) see every point; outside it 0 and 1 see the first half,
// 2 and 3 the first quarter.
bool fewer_points_further_out(int k, int i, int) {
  if (k >= 4) return true;
  return i < (k <= 1 ? kPoints / 2 : kPoints / 4);
}

// The cap on fixed keyframes keeps those that see most of the window's points (ties: the older),
// leaves out the observations of the others and keeps every point of the window.
TEST(BaProblem, CapsTheFixedKeyframesAtThoseSharingMostPoints) {
  const std::vector<double> scales{1.0, 1.2, 1.44};
  Map map;
  fill_redundant_map(map, 6, scales, fewer_points_further_out);
  const BaProblem all = collect_ba_problem(map, {5, 4}, scales);
  EXPECT_EQ(all.local_ids, (std::vector<Id>{4, 5}));
  EXPECT_EQ(all.fixed_ids, (std::vector<Id>{0, 1, 2, 3}));
  EXPECT_EQ(all.observations.size(), std::size_t{2 * kPoints + 2 * kPoints / 2 + 2 * kPoints / 4});
  const BaProblem three = collect_ba_problem(map, {5, 4}, scales, 3);
  EXPECT_EQ(three.fixed_ids, (std::vector<Id>{0, 1, 2}));
  EXPECT_EQ(three.observations.size(), std::size_t{2 * kPoints + 2 * kPoints / 2 + kPoints / 4});
  const BaProblem one = collect_ba_problem(map, {5, 4}, scales, 1);
  EXPECT_EQ(one.fixed_ids, (std::vector<Id>{0}));
  EXPECT_EQ(one.point_ids.size(), std::size_t{kPoints});
  EXPECT_EQ(one.poses.size(), 3u);
  for (const BaObservation& o : one.observations) {
    const Id keyframe = one.observation_keys[static_cast<std::size_t>(&o - one.observations.data())].second;
    EXPECT_NE(keyframe, 1);
    EXPECT_NE(keyframe, 2);
    EXPECT_NE(keyframe, 3);
    EXPECT_LT(o.pose, one.poses.size());
  }
  EXPECT_TRUE(one.poses.back().fixed);
  EXPECT_FALSE(one.poses.front().fixed);
}

}  // namespace
}  // namespace sp
