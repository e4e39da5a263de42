#pragma once
// A synthetic world for tracking and mapping tests: random 3D points, each with its own random
// ORB descriptor, seen by an ideal pinhole camera. A frame is the exact projection of the visible
// points (keypoints at level 0, the true depth and virtual right coordinate), so estimates can be
// compared with the truth.
#include <opencv2/core.hpp>

#include <random>
#include <vector>

#include "feature/measurements.h"
#include "feature/orb_extractor.h"
#include "optim/reprojection.h"
#include "tracking/tracker.h"

namespace sp::testing {

struct SyntheticWorld {
  static constexpr int kWidth = 640, kHeight = 480;
  static constexpr double kFocal = 500.0, kBaseline = 0.08;

  std::vector<Eigen::Vector3d> points;  // in the world
  cv::Mat descriptors;                  // one random row per point

  // `count` points in x in [-half_width, half_width], y in 0.75 of that, z in [2.5, 6] m.
  explicit SyntheticWorld(int count, double half_width = 3.0, unsigned seed = 7) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> xy(-half_width, half_width), z(2.5, 6.0);
    for (int i = 0; i < count; ++i) points.emplace_back(xy(rng), std::min(0.75 * xy(rng), 2.25), z(rng));
    descriptors = cv::Mat(count, OrbExtractor::kDescriptorBytes, CV_8UC1);
    cv::RNG(seed).fill(descriptors, cv::RNG::UNIFORM, 0, 256);
  }

  static PinholeCamera camera() {
    PinholeOptions k;
    k.fx = k.fy = kFocal;
    k.cx = kWidth / 2.0;
    k.cy = kHeight / 2.0;
    return PinholeCamera(k, kWidth, kHeight);
  }
  static ProjectionModel model() { return {kFocal, kFocal, kWidth / 2.0, kHeight / 2.0, kFocal * kBaseline}; }

  // The frame a camera at T_cw sees; `visible` (optional) gets the world point of each feature.
  TrackingFrame frame(std::size_t index, const SE3& T_cw, std::vector<int>* visible = nullptr) const {
    const PinholeCamera cam = camera();
    TrackingFrame f;
    f.index = index;
    f.stamp = Timestamp::from_nanoseconds(static_cast<std::int64_t>(index) * 33'333'333);
    std::vector<int> rows;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p_c = T_cw * points[i];
      if (p_c.z() <= 0.1) continue;
      const Eigen::Vector2d uv = cam.project_undistorted(p_c);
      if (!cam.in_image(uv)) continue;
      cv::KeyPoint k(static_cast<float>(uv.x()), static_cast<float>(uv.y()), 31.0f);
      k.octave = 0;
      f.features.keypoints.push_back(k);
      f.features.undistorted.emplace_back(k.pt.x, k.pt.y);
      f.depth.depth.push_back(static_cast<float>(p_c.z()));
      f.depth.right_u.push_back(static_cast<float>(k.pt.x - kFocal * kBaseline / p_c.z()));
      rows.push_back(static_cast<int>(i));
    }
    f.features.descriptors = cv::Mat(static_cast<int>(rows.size()), OrbExtractor::kDescriptorBytes, CV_8UC1);
    for (std::size_t r = 0; r < rows.size(); ++r)
      descriptors.row(rows[r]).copyTo(f.features.descriptors.row(static_cast<int>(r)));
    if (visible) *visible = rows;
    return f;
  }
};

inline SE3 camera_pose(const Eigen::Vector3d& centre, double yaw_rad) {
  // Camera looking along +z of the world, rotated about the world y axis by yaw; T_cw.
  const Eigen::Matrix3d R_wc = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  SE3 T_wc = SE3::Identity();
  T_wc.linear() = R_wc;
  T_wc.translation() = centre;
  return T_wc.inverse();
}

inline double translation_error(const SE3& a, const SE3& b) {
  return (a.inverse().translation() - b.inverse().translation()).norm();
}

inline double rotation_error_deg(const SE3& a, const SE3& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle() * 180.0 / M_PI;
}

}  // namespace sp::testing
