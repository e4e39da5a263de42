// The depth test for unlabelled movers (dynamic/mover_check.h) on rendered depth: a camera looking
// at a wall 4 m away with a box 2 m away in front of it, moving sideways. A still box gives no
// mover (its occlusion boundary moves across the wall every frame: the one-sided test must not
// take that for motion); a box moving on its own is masked; a map point where nothing is any more
// is seen through, and one on the wall or hidden behind the box is not.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "dynamic/mover_check.h"

namespace sp {
namespace {

constexpr int kWidth = 320, kHeight = 240;
constexpr double kFocal = 260.0;
constexpr double kWallZ = 4.0;    // [m] world z of the wall (the camera looks along +z)
constexpr double kBoxZ = 2.0;     // [m] world z of the box's face
constexpr double kBoxSide = 0.6;  // [m]
constexpr double kStep = 0.03;    // [m] the camera's sideways motion per frame
constexpr double kDepthFactor = 5000.0;
constexpr int kFrames = 40;

PinholeCamera camera() {
  PinholeOptions k;
  k.fx = k.fy = kFocal;
  k.cx = kWidth / 2.0;
  k.cy = kHeight / 2.0;
  return PinholeCamera(k, kWidth, kHeight);
}

SE3 pose_at(int frame) {  // T_cw of a camera at x = frame * kStep, looking along +z
  SE3 T_wc = SE3::Identity();
  T_wc.translation() = Eigen::Vector3d(frame * kStep, 0.0, 0.0);
  return T_wc.inverse();
}

// Raw 16-bit depth of the wall and the box (its centre at world x = box_x), seen from `frame`.
cv::Mat render(int frame, double box_x) {
  const Eigen::Vector3d centre = pose_at(frame).inverse().translation();
  cv::Mat raw(kHeight, kWidth, CV_16UC1);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const double rx = (u + 0.5 - kWidth / 2.0) / kFocal, ry = (v + 0.5 - kHeight / 2.0) / kFocal;
      const double x = centre.x() + rx * kBoxZ, y = ry * kBoxZ;
      const bool box = std::abs(x - box_x) <= kBoxSide / 2 && std::abs(y) <= kBoxSide / 2;
      raw.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>((box ? kBoxZ : kWallZ) * kDepthFactor);
    }
  }
  return raw;
}

cv::Mat box_pixels(int frame, double box_x) {  // at image resolution
  cv::Mat raw = render(frame, box_x);
  return raw < kWallZ * kDepthFactor - 1;
}

MoverCheckOptions options() {
  MoverCheckOptions o;
  o.min_region_px = 400;
  return o;
}

cv::Mat depth_of(const cv::Mat& raw, const MoverCheckOptions& o) {
  return MoverCheck::scaled_depth(raw, kDepthFactor, o.scale, 0.1, 10.0);
}

TEST(MoverCheck, ScaledDepthSamplesEachCellAndDropsDepthOutOfRange) {
  cv::Mat raw(8, 8, CV_16UC1, cv::Scalar(10000));  // 2 m
  raw.at<std::uint16_t>(1, 1) = 0;                 // the centre of cell (0, 0) at scale 2: no depth
  raw.at<std::uint16_t>(3, 5) = 60000;             // 12 m, beyond far
  const cv::Mat depth = MoverCheck::scaled_depth(raw, kDepthFactor, 2, 0.1, 10.0);
  ASSERT_EQ(depth.size(), cv::Size(4, 4));
  EXPECT_EQ(depth.at<float>(0, 0), 0.0F);
  EXPECT_EQ(depth.at<float>(1, 2), 0.0F);
  EXPECT_FLOAT_EQ(depth.at<float>(2, 2), 2.0F);
}

TEST(MoverCheck, AStillBoxIsNoMoverWhileTheCameraMovesPastIt) {
  const MoverCheckOptions o = options();
  MoverCheck check(o, camera());
  for (int frame = 0; frame < kFrames; ++frame) {
    const MoverMask movers = check.detect(frame, pose_at(frame), depth_of(render(frame, 0.5), o));
    EXPECT_EQ(movers.regions, 0u) << "frame " << frame;
    EXPECT_TRUE(movers.mask.empty()) << "frame " << frame;
  }
}

TEST(MoverCheck, ABoxMovingOnItsOwnIsMasked) {
  const MoverCheckOptions o = options();
  MoverCheck check(o, camera());
  constexpr double kBoxSpeed = 0.02;  // [m] per frame, the same way as the camera
  constexpr int kInView = 30;         // frames the whole box stays in view
  for (int frame = 0; frame < kInView; ++frame) {
    const double box_x = 0.3 + frame * (kStep + kBoxSpeed);
    const MoverMask movers = check.detect(frame, pose_at(frame), depth_of(render(frame, box_x), o));
    if (frame < o.baseline_frames) {
      EXPECT_TRUE(movers.mask.empty()) << "no baseline yet at frame " << frame;
      continue;
    }
    ASSERT_FALSE(movers.mask.empty()) << "frame " << frame;
    const cv::Mat box = box_pixels(frame, box_x);
    const double covered = cv::countNonZero(box & movers.mask) / static_cast<double>(cv::countNonZero(box));
    EXPECT_GE(covered, 0.9) << "frame " << frame;
    // Beyond the box only the growth margin: the wall at its depth stays out.
    cv::Mat near_box;
    cv::dilate(box, near_box,
               cv::getStructuringElement(cv::MORPH_RECT,
                                         cv::Size(2 * o.grow_px + 2 * o.scale + 1, 2 * o.grow_px + 2 * o.scale + 1)));
    EXPECT_EQ(cv::countNonZero(movers.mask & ~near_box), 0) << "frame " << frame;
  }
}

// When most of what both frames see seems to have moved in, the poses are what is wrong (a
// blurred frame a degree off makes every slanted surface seem nearer): no evidence.
TEST(MoverCheck, ABaselineWhereMostOfTheViewMovedInGivesNoEvidence) {
  const MoverCheckOptions o = options();
  MoverCheck check(o, camera());
  for (int frame = 0; frame <= o.baseline_frames; ++frame) {
    cv::Mat raw = render(frame, 0.5);
    if (frame == o.baseline_frames) raw = raw * 0.7;  // everything 30 % nearer
    const MoverMask movers = check.detect(frame, pose_at(frame), depth_of(raw, o));
    if (frame < o.baseline_frames) continue;
    ASSERT_EQ(movers.moved_share.size(), 1u);
    EXPECT_GT(movers.moved_share[0], o.max_moved_share);
    EXPECT_EQ(movers.regions, 0u);
  }
}

TEST(MoverCheck, APointWhereNothingIsAnyMoreIsSeenThroughAndOthersAreNot) {
  MoverCheckOptions o = options();
  o.see_through_frames = 2;
  MoverCheck check(o, camera());
  const long long kFloating = 1, kOnTheWall = 2, kBehindTheBox = 3;
  for (int frame = 0; frame < 3; ++frame) {
    check.detect(frame, pose_at(frame), depth_of(render(frame, 0.0), o));
    const SE3 T_cw = pose_at(frame);
    const std::vector<PointInView> points{
        {kFloating, T_cw * Eigen::Vector3d(-0.8, 0.2, 3.0)},      // 1 m in front of the wall, nothing there
        {kOnTheWall, T_cw * Eigen::Vector3d(-0.8, 0.2, kWallZ)},  // on the wall
        {kBehindTheBox, T_cw * Eigen::Vector3d(0.0, 0.0, 3.0)},   // behind the box: hidden, not seen through
    };
    const std::vector<long long> through = check.seen_through(points);
    if (frame == 0) {
      EXPECT_TRUE(through.empty());  // once is not enough
    } else {
      EXPECT_EQ(through, std::vector<long long>{kFloating}) << "frame " << frame;
    }
  }
}

}  // namespace
}  // namespace sp
