#include "camera/stereo_rig.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace sp {

namespace {

cv::Mat camera_matrix(const PinholeOptions& k) {
  return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

cv::Mat distortion(const PinholeOptions& k) { return (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3); }

// stereoRectify's alpha: 0 keeps only pixels valid in both rectified images (no black borders).
constexpr double kRectifyAlphaValidOnly = 0.0;

}  // namespace

StereoRig::StereoRig(const CameraOptions& camera) {
  if (camera.type != SensorType::Stereo) throw ConfigError("camera.type must be 'stereo' for a stereo rig");
  already_rectified_ = camera.rectified;
  if (already_rectified_) {
    PinholeOptions k = camera.left;
    k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0.0;
    rectified_ = PinholeCamera(k, camera.width, camera.height);
    baseline_ = camera.baseline;
    return;
  }
  if (!camera.right || camera.right_from_left.size() != 16) {
    throw ConfigError("raw stereo needs camera.right and camera.right_from_left (16 numbers)");
  }
  raw_left_ = PinholeCamera(camera.left, camera.width, camera.height);
  raw_right_ = PinholeCamera(*camera.right, camera.width, camera.height);
  const SE3 T_rl = se3_from_row_major(camera.right_from_left);
  cv::Mat R, t;
  cv::eigen2cv(Eigen::Matrix3d(T_rl.linear()), R);
  cv::eigen2cv(Eigen::Vector3d(T_rl.translation()), t);
  const cv::Size size(camera.width, camera.height);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(camera_matrix(camera.left), distortion(camera.left), camera_matrix(*camera.right),
                    distortion(*camera.right), size, R, t, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY,
                    kRectifyAlphaValidOnly, size);
  PinholeOptions k;
  k.fx = P1.at<double>(0, 0);
  k.fy = P1.at<double>(1, 1);
  k.cx = P1.at<double>(0, 2);
  k.cy = P1.at<double>(1, 2);
  rectified_ = PinholeCamera(k, camera.width, camera.height);
  // P2 = [fx 0 cx -fx*b; ...] for a horizontal rig.
  baseline_ = -P2.at<double>(0, 3) / P2.at<double>(0, 0);
  if (!(baseline_ > 0.0)) {
    throw ConfigError(
        "camera.right_from_left does not put the right camera to the right of the left "
        "one (rectified baseline " +
        std::to_string(baseline_) + " m)");
  }
  cv::cv2eigen(R1, R_left_);
  cv::cv2eigen(R2, R_right_);
  cv::initUndistortRectifyMap(camera_matrix(camera.left), distortion(camera.left), R1, P1, size, CV_32FC1, map_left_x_,
                              map_left_y_);
  cv::initUndistortRectifyMap(camera_matrix(*camera.right), distortion(*camera.right), R2, P2, size, CV_32FC1,
                              map_right_x_, map_right_y_);
}

void StereoRig::rectify(const cv::Mat& left_raw, const cv::Mat& right_raw, cv::Mat& left_out,
                        cv::Mat& right_out) const {
  if (already_rectified_) {
    left_out = left_raw.clone();
    right_out = right_raw.clone();
    return;
  }
  cv::remap(left_raw, left_out, map_left_x_, map_left_y_, cv::INTER_LINEAR);
  cv::remap(right_raw, right_out, map_right_x_, map_right_y_, cv::INTER_LINEAR);
}

cv::Mat StereoRig::rectify_left(const cv::Mat& left_raw) const {
  if (already_rectified_) return left_raw;
  cv::Mat out;
  cv::remap(left_raw, out, map_left_x_, map_left_y_, cv::INTER_LINEAR);
  return out;
}

Eigen::Vector2d StereoRig::rectify_point(const PinholeCamera& raw, const Eigen::Matrix3d& R,
                                         const Eigen::Vector2d& pixel) const {
  if (already_rectified_) return pixel;
  const Eigen::Vector3d ray = R * raw.unproject(pixel, 1.0);
  return rectified_.project_undistorted(ray);
}

Eigen::Vector2d StereoRig::rectify_left_point(const Eigen::Vector2d& raw_pixel) const {
  return rectify_point(raw_left_, R_left_, raw_pixel);
}

Eigen::Vector2d StereoRig::rectify_right_point(const Eigen::Vector2d& raw_pixel) const {
  // The ray is rotated into the rectified right frame, whose intrinsics equal the rectified left
  // ones (zero disparity at infinity); the baseline shift is implicit in the right-frame ray.
  return rectify_point(raw_right_, R_right_, raw_pixel);
}

}  // namespace sp
