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

// A keyframe that measured the point's depth weighs 2, one that saw it in one image 1.
TEST(Map, ObservationWeightCountsKeyframesWithDepthTwice) {
  Map map;
  KeyFrame with_depth = keyframe_with(2, 0.0), without_depth = keyframe_with(2, 0.1);
  with_depth.depth.depth = {1.5f, DepthMeasurements::kNone};
  with_depth.depth.right_u = {100.0f, DepthMeasurements::kNone};
  without_depth.depth.depth = {DepthMeasurements::kNone, DepthMeasurements::kNone};
  without_depth.depth.right_u = {DepthMeasurements::kNone, DepthMeasurements::kNone};
  const Id a = map.add_keyframe(with_depth);
  const Id b = map.add_keyframe(without_depth);
  const Id c = map.add_keyframe(keyframe_with(2, 0.2));  // no depth measurements at all
  const Id p = map.add_point(MapPoint{}), q = map.add_point(MapPoint{});
  map.add_observation(p, a, 0);
  EXPECT_EQ(map.observation_weight(*map.point(p)), Map::kDepthObservationWeight);
  map.add_observation(p, b, 0);
  map.add_observation(p, c, 0);
  EXPECT_EQ(map.observation_weight(*map.point(p)), Map::kDepthObservationWeight + 2);
  map.add_observation(q, a, 1);  // keypoint 1 of a has no depth
  EXPECT_EQ(map.observation_weight(*map.point(q)), 1);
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
    descriptors.reserve(views.size());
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

// The table by id (map/id_table.h) follows every insertion, replacement and erasure, and a
// pointer it gives stays valid while other entities come and go.
TEST(IdTable, LookupsFollowPutReplaceEraseAndPointersStayValid) {
  IdTable<int> table;
  EXPECT_EQ(table.find(0), nullptr);
  EXPECT_EQ(table.find(-1), nullptr);
  table.put(0, 10);
  int* first = table.find(0);
  ASSERT_NE(first, nullptr);
  for (int id = 1; id < 1000; ++id) table.put(id, 10 * id);
  EXPECT_EQ(table.find(0), first);  // std::map nodes never move
  EXPECT_EQ(*table.find(999), 9990);
  EXPECT_EQ(table.find(1000), nullptr);
  table.put(5, -5);  // replaced in place
  EXPECT_EQ(*table.find(5), -5);
  EXPECT_EQ(table.size(), 1000u);
  for (int id = 0; id < 1000; id += 2) table.erase(id);
  EXPECT_EQ(table.find(0), nullptr);
  EXPECT_EQ(*table.find(1), 10);
  EXPECT_EQ(table.size(), 500u);
  EXPECT_EQ(table.entries().begin()->first, 1);  // iteration stays in id order
  table.erase(12345);                            // an id never given: nothing happens
  EXPECT_THROW(table.put(-2, 0), Error);
  table.clear();
  EXPECT_EQ(table.find(1), nullptr);
  EXPECT_TRUE(table.empty());
}

// Map lookups after erasures and a merge find exactly the entities the map holds.
TEST(Map, LookupsByIdFollowErasureAndAbsorb) {
  Map map, other;
  const Id k = map.add_keyframe(keyframe_with(2, 0.0));
  const Id p = map.add_point(MapPoint{});
  const Id q = map.add_point(MapPoint{});
  map.add_observation(p, k, 0);
  map.add_observation(q, k, 1);
  map.erase_point(p);
  EXPECT_EQ(map.point(p), nullptr);
  EXPECT_EQ(map.point(q)->id, q);
  EXPECT_EQ(map.points_seen_by({k}), std::vector<Id>{q});
  const Id ok = other.add_keyframe(keyframe_with(1, 1.0));
  const Id op = other.add_point(MapPoint{});
  other.add_observation(op, ok, 0);
  const MapRemap remap = map.absorb(other, SE3::Identity());
  EXPECT_EQ(other.point(op), nullptr);
  EXPECT_EQ(other.keyframe(ok), nullptr);
  const Id moved_point = remap.points.at(op), moved_keyframe = remap.keyframes.at(ok);
  ASSERT_NE(map.point(moved_point), nullptr);
  EXPECT_EQ(map.point(moved_point)->id, moved_point);
  EXPECT_EQ(map.keyframe(moved_keyframe)->id, moved_keyframe);
  EXPECT_EQ(map.points_seen_by({k, moved_keyframe}), (std::vector<Id>{q, moved_point}));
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

// A small map of its own: keyframes in a chain (spanning tree along it), points seen by neighbours.
struct ChainMap {
  Map map;
  std::vector<Id> keyframes, points;
  explicit ChainMap(int count, WordId first_word = 1) {
    for (int n = 0; n < count; ++n) {
      KeyFrame k = keyframe_with(40, 0.1 * n);  // keypoints 0-19: points shared with the next, 20-39: the last
      k.bow.words = {{first_word + static_cast<WordId>(n), 1.0}};
      keyframes.push_back(map.add_keyframe(std::move(k)));
    }
    for (std::size_t n = 1; n < keyframes.size(); ++n) {
      for (int i = 0; i < 20; ++i) {
        MapPoint p;
        p.position = {0.1 * static_cast<double>(n), 0.01 * i, 2.0};
        p.first_keyframe = keyframes[n - 1];
        const Id id = map.add_point(std::move(p));
        map.add_observation(id, keyframes[n - 1], i);
        map.add_observation(id, keyframes[n], 20 + i);
        points.push_back(id);
      }
      map.update_connections(keyframes[n]);
    }
  }
};

TEST(Map, AbsorbMovesEveryKeyframeAndPointWithNewIdsAndItsFrame) {
  ChainMap a(2), b(3, 100);
  b.map.keyframe(b.keyframes[2])->loop_edges = {b.keyframes[0]};
  b.map.keyframe(b.keyframes[0])->loop_edges = {b.keyframes[2]};
  const std::size_t kf_a = a.map.keyframes().size(), pt_a = a.map.points().size();
  const std::size_t kf_b = b.map.keyframes().size(), pt_b = b.map.points().size();
  SE3 T_ab = SE3::Identity();
  T_ab.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_ab.translation() = Eigen::Vector3d(1.0, -2.0, 0.5);
  const MapPoint point_before = *b.map.point(b.points[5]);
  const KeyFrame keyframe_before = *b.map.keyframe(b.keyframes[1]);

  const MapRemap remap = a.map.absorb(b.map, T_ab);

  EXPECT_TRUE(b.map.keyframes().empty() && b.map.points().empty());
  EXPECT_EQ(b.map.corrections(), 1u);  // work copied from b before is dropped
  EXPECT_EQ(a.map.keyframes().size(), kf_a + kf_b);
  EXPECT_EQ(a.map.points().size(), pt_a + pt_b);
  ASSERT_EQ(remap.keyframes.size(), kf_b);
  for (const auto& [old_id, new_id] : remap.keyframes) EXPECT_GE(new_id, static_cast<Id>(kf_a));
  // Positions and poses in a's frame: the same camera sees the same point at the same place.
  const MapPoint& p = *a.map.point(remap.points.at(b.points[5]));
  EXPECT_TRUE(p.position.isApprox(T_ab * point_before.position));
  const KeyFrame& k = *a.map.keyframe(remap.keyframes.at(b.keyframes[1]));
  EXPECT_TRUE((k.T_cw * p.position).isApprox(keyframe_before.T_cw * point_before.position));
  // Every cross-reference follows the new ids.
  for (const auto& [keyframe, keypoint] : p.observations) {
    ASSERT_NE(a.map.keyframe(keyframe), nullptr);
    EXPECT_EQ(a.map.keyframe(keyframe)->points[static_cast<std::size_t>(keypoint)], p.id);
  }
  EXPECT_EQ(p.first_keyframe, remap.keyframes.at(point_before.first_keyframe));
  EXPECT_EQ(k.parent, remap.keyframes.at(keyframe_before.parent));
  for (const auto& [other, weight] : k.covisible) EXPECT_EQ(a.map.keyframe(other)->covisible.at(k.id), weight);
  EXPECT_EQ(a.map.keyframe(remap.keyframes.at(b.keyframes[2]))->loop_edges,
            std::set<Id>{remap.keyframes.at(b.keyframes[0])});
  // b's keyframes are in a's database under their new ids; the next ids come after them.
  EXPECT_EQ(a.map.indexed_keyframes(), kf_a + kf_b);
  const auto candidates = a.map.place_candidates(keyframe_before.bow, PlaceQueryOptions{});
  ASSERT_FALSE(candidates.empty());
  EXPECT_EQ(candidates.front().keyframe, k.id);
  EXPECT_GT(a.map.add_keyframe(keyframe_with(1, 0.0)), remap.keyframes.rbegin()->second);
}

TEST(Map, TransformMovesTheWholeMapRigidly) {
  ChainMap chain(3);
  SE3 T = SE3::Identity();
  T.linear() = Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.2, 0.4, -1.0);
  const std::map<Id, MapPoint> points = chain.map.points();
  const std::map<Id, KeyFrame> keyframes = chain.map.keyframes();
  chain.map.transform(T);
  for (const auto& [id, p] : points) {
    EXPECT_TRUE(chain.map.point(id)->position.isApprox(T * p.position));
    for (const auto& [keyframe, keypoint] : p.observations) {  // seen from the same camera as before
      const Eigen::Vector3d seen = chain.map.keyframe(keyframe)->T_cw * chain.map.point(id)->position;
      EXPECT_TRUE(seen.isApprox(keyframes.at(keyframe).T_cw * p.position));
    }
  }
}

TEST(Map, GraftTreeReRootsTheOtherTreeUnderTheGivenParent) {
  Map map;
  std::vector<Id> ids;
  ids.reserve(6);
  for (int n = 0; n < 6; ++n) ids.push_back(map.add_keyframe(keyframe_with(1, 0.1 * n)));
  // two trees: 0 <- 1 <- 2 and 3 <- 4 <- 5
  map.keyframe(ids[1])->parent = ids[0];
  map.keyframe(ids[2])->parent = ids[1];
  map.keyframe(ids[4])->parent = ids[3];
  map.keyframe(ids[5])->parent = ids[4];
  EXPECT_EQ(map.tree_root(ids[5]), ids[3]);
  map.graft_tree(ids[4], ids[2]);  // 4 becomes its tree's root, below 2
  EXPECT_EQ(map.keyframe(ids[4])->parent, ids[2]);
  EXPECT_EQ(map.keyframe(ids[3])->parent, ids[4]);
  EXPECT_EQ(map.keyframe(ids[5])->parent, ids[4]);
  for (Id id : ids) EXPECT_EQ(map.tree_root(id), ids[0]);
  map.graft_tree(ids[5], ids[1]);  // the same tree now: nothing changes (no cycle)
  EXPECT_EQ(map.keyframe(ids[5])->parent, ids[4]);
}

TEST(Atlas, AMergedMapCannotBecomeActiveAndItsKeyframesAreFoundInTheOther) {
  Atlas atlas;
  atlas.start_new_map();
  atlas.start_new_map();                  // maps 0, 1, 2; 2 active
  EXPECT_FALSE(atlas.begin_merge(2, 0));  // the active map is never merged away
  ASSERT_TRUE(atlas.begin_merge(0, 2));
  EXPECT_FALSE(atlas.begin_merge(0, 1));  // already being merged
  EXPECT_FALSE(atlas.set_active(0));      // tracking cannot go into it any more
  EXPECT_EQ(atlas.active_index(), 2u);
  atlas.finish_merge({0, 2, 40, {{5, 17}, {6, 18}}});
  EXPECT_EQ(atlas.merged_into(0), std::optional<std::size_t>(2));
  EXPECT_EQ(atlas.merged_into(1), std::nullopt);
  EXPECT_EQ(atlas.live_maps(), 2u);
  EXPECT_EQ(atlas.resolve(0, 6), (std::pair<std::size_t, Id>{2, 18}));
  EXPECT_EQ(atlas.resolve(0, 9), (std::pair<std::size_t, Id>{2, kNoId}));  // not carried over
  EXPECT_EQ(atlas.resolve(1, 6), (std::pair<std::size_t, Id>{1, 6}));
  ASSERT_TRUE(atlas.set_active(1));
  ASSERT_TRUE(atlas.begin_merge(2, 1));  // map 2 (holding map 0's keyframes) merged on into 1
  atlas.finish_merge({2, 1, 90, {{18, 3}}});
  EXPECT_EQ(atlas.resolve(0, 6), (std::pair<std::size_t, Id>{1, 3}));  // through both merges
  EXPECT_FALSE(atlas.set_active(2));
  EXPECT_EQ(atlas.live_maps(), 1u);
}

TEST(Atlas, ACancelledMergeLeavesTheMapLive) {
  Atlas atlas;
  atlas.start_new_map();  // maps 0, 1; 1 active
  ASSERT_TRUE(atlas.begin_merge(0, 1));
  atlas.cancel_merge(0);
  EXPECT_EQ(atlas.merged_into(0), std::nullopt);
  EXPECT_EQ(atlas.live_maps(), 2u);
  EXPECT_TRUE(atlas.set_active(0));
}

}  // namespace
}  // namespace sp
