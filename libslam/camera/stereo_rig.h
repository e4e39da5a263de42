#pragma once
// Stereo geometry. Everything downstream sees a rectified pair: a pinhole camera without
// distortion, shared by left and right, and a baseline along +x of the left camera. A pair that
// is already rectified (KITTI, the simulator) passes through; a raw pair (EuRoC) is rectified
// with OpenCV (stereoRectify, zero disparity at infinity, only valid pixels kept) once at
// start-up, and every frame is remapped with the precomputed maps.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "camera/camera_options.h"
#include "camera/pinhole.h"
#include "core/se3.h"

namespace sp {

class StereoRig {
 public:
  // Throws ConfigError when the camera section does not describe a stereo pair.
  explicit StereoRig(const CameraOptions& camera);

  bool needs_rectification() const { return !already_rectified_; }
  // The rectified camera (no distortion), valid for left and right images after rectify().
  const PinholeCamera& rectified() const { return rectified_; }
  double baseline() const { return baseline_; }
  double bf() const { return rectified_.intrinsics().fx * baseline_; }

  // Remaps a raw pair into the rectified geometry (a copy when already rectified).
  void rectify(const cv::Mat& left_raw, const cv::Mat& right_raw, cv::Mat& left_out, cv::Mat& right_out) const;
  // The left image alone (any type, e.g. colour for segmentation) in the rectified geometry.
  cv::Mat rectify_left(const cv::Mat& left_raw) const;
  // Where a raw pixel lands in the rectified left / right image.
  Eigen::Vector2d rectify_left_point(const Eigen::Vector2d& raw_pixel) const;
  Eigen::Vector2d rectify_right_point(const Eigen::Vector2d& raw_pixel) const;
  // Rotation from the raw left camera frame to the rectified left frame (R1 of stereoRectify).
  const Eigen::Matrix3d& rectified_from_raw_left() const { return R_left_; }

 private:
  Eigen::Vector2d rectify_point(const PinholeCamera& raw, const Eigen::Matrix3d& R, const Eigen::Vector2d& pixel) const;

  bool already_rectified_ = true;
  PinholeCamera rectified_;
  double baseline_ = 0.0;
  PinholeCamera raw_left_;
  PinholeCamera raw_right_;
  Eigen::Matrix3d R_left_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_right_ = Eigen::Matrix3d::Identity();
  cv::Mat map_left_x_, map_left_y_, map_right_x_, map_right_y_;
};

}  // namespace sp
