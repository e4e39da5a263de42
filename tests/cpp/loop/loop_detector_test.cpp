// Loop detection on a synthetic world made of two identical rooms (the same points and descriptors,
// 8 m apart): a camera drives from the first room to the second and back with growing drift. The
// second room passes every appearance and geometry test against the first; only the drift check
// tells the false loop from the true revisit at the end.
#include <gtest/gtest.h>

#include "loop/loop_detector.h"
#include "place/vocabulary_training.h"
#include "support/synthetic_world.h"

namespace sp {
namespace {

using testing::camera_pose;
using testing::SyntheticWorld;

const std::vector<double> kScales{1.0, 1.2, 1.44, 1.728};
constexpr double kRoomOffset = 8.0;  // [m] between the twin rooms
constexpr double kStep = 0.4;        // [m] between keyframes
constexpr int kDirectIndexLevelsUp = 1;

// A small vocabulary from the room's descriptors, cut into "images" of 40 (the IDF weights need
// words that not every image has).
Vocabulary trained_on(const cv::Mat& descriptors) {
  constexpr int kPerImage = 40;
  std::vector<cv::Mat> images;
  for (int row = 0; row + kPerImage <= descriptors.rows; row += kPerImage)
    images.push_back(descriptors.rowRange(row, row + kPerImage));
  VocabularyTrainingOptions training;
  training.branching = 8;
  training.levels = 2;
  training.threads = 1;
  return train_vocabulary(images, training);
}

struct TwinRooms {
  SyntheticWorld world{400, 2.0, 11};
  Vocabulary vocabulary = trained_on(world.descriptors);  // one room's descriptors: the twin's are the same
  Map map;
  std::vector<Id> forward, back;  // keyframes of the two passes

  TwinRooms() {
    const std::size_t n = world.points.size();
    for (std::size_t i = 0; i < n; ++i) world.points.push_back(world.points[i] + Eigen::Vector3d(kRoomOffset, 0, 0));
    cv::Mat twice;
    cv::vconcat(world.descriptors, world.descriptors, twice);
    world.descriptors = twice;
    std::map<int, Id> points_forward, points_back;
    const int steps = static_cast<int>(kRoomOffset / kStep);
    for (int i = 0; i <= steps; ++i) forward.push_back(add(i * kStep, SE3::Identity(), points_forward));
    // The way back drifts: 1 cm and 0.05 deg more per keyframe, so the revisit is ~0.2 m off.
    for (int i = steps; i >= 0; --i) {
      const double k = steps - i + 1;
      SE3 drift = SE3::Identity();
      drift.linear() = Eigen::AngleAxisd(0.05 * k * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
      drift.translation() = Eigen::Vector3d(0.0, 0.01 * k, 0.0);
      back.push_back(add(i * kStep, drift, points_back));
    }
  }

  // A keyframe at x (true pose) placed at T_cw * drift, observing the pass's points by world point
  // (new ones placed from the measured depth in the drifted frame).
  Id add(double x, const SE3& drift, std::map<int, Id>& points) {
    const SE3 truth = camera_pose({x, 0.0, 0.0}, 0.0);
    std::vector<int> seen;
    const TrackingFrame frame = world.frame(static_cast<std::size_t>(map.keyframes().size()), truth, &seen);
    KeyFrame kf;
    kf.frame_index = map.keyframes().size();
    kf.T_cw = truth * drift;
    kf.features = frame.features;
    kf.depth = frame.depth;
    kf.bow = vocabulary.transform(frame.features.descriptors, kDirectIndexLevelsUp, kf.words);
    const SE3 T_wc = kf.T_cw.inverse();
    const Id id = map.add_keyframe(std::move(kf));
    for (std::size_t f = 0; f < seen.size(); ++f) {
      auto it = points.find(seen[f]);
      if (it == points.end()) {
        MapPoint p;
        p.position =
            T_wc * SyntheticWorld::camera().unproject_undistorted(frame.features.undistorted[f], frame.depth.depth[f]);
        p.first_keyframe = id;
        it = points.emplace(seen[f], map.add_point(std::move(p))).first;
      }
      map.add_observation(it->second, id, static_cast<int>(f));
      map.update_point_statistics(it->second, kScales);
    }
    map.update_connections(id);
    return id;
  }
};

LoopDetection detect(const TwinRooms& rooms, Id keyframe, const LoopOptions& options) {
  PlaceOptions place;
  place.direct_index_depth = rooms.vocabulary.levels() - kDirectIndexLevelsUp;
  const PoseSearch search(SyntheticWorld::model(), SyntheticWorld::camera(), kScales);
  LoopDetector detector(options, place, search);
  return detector.detect(keyframe, rooms.map);
}

TEST(LoopDetector, TheTwinRoomIsNoLoopButTheRevisitIs) {
  const TwinRooms rooms;
  // The last keyframe of the way there sees the second room exactly as the first keyframe saw the
  // first: verified, but its correction is the 8 m between the rooms after an 8 m path.
  const LoopDetection twin = detect(rooms, rooms.forward.back(), LoopOptions{});
  EXPECT_GE(twin.verified, 1u);
  EXPECT_GE(twin.implausible, 1u);
  EXPECT_FALSE(twin.loop);
  EXPECT_FALSE(twin.pending);

  // Without the drift check the same keyframe closes a false loop with the first one.
  LoopOptions unchecked;
  unchecked.max_drift_ratio = 10.0;
  const LoopDetection aliased = detect(rooms, rooms.forward.back(), unchecked);
  ASSERT_TRUE(aliased.loop);
  EXPECT_EQ(aliased.loop->candidate, rooms.forward.front());

  // Back at the start the drift is ~0.2 m after 16 m: the true loop closes, with the first keyframe.
  const LoopDetection revisit = detect(rooms, rooms.back.back(), LoopOptions{});
  ASSERT_TRUE(revisit.loop);
  EXPECT_EQ(revisit.loop->candidate, rooms.forward.front());
  EXPECT_GE(revisit.loop->confirmations, 2u);
  const SE3 corrected = revisit.loop->T_kc * rooms.map.keyframe(revisit.loop->candidate)->T_cw;
  EXPECT_LT(testing::translation_error(corrected, camera_pose({0.0, 0.0, 0.0}, 0.0)), 0.01);
}

}  // namespace
}  // namespace sp
