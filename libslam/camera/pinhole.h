#pragma once
// Pinhole camera with radial-tangential distortion.
//
// A point p_c = (x, y, z) in the camera frame (z forward, x right, y down) has normalised
// coordinates m = (x/z, y/z). Distortion maps m to m_d:
//   r^2 = mx^2 + my^2,  radial = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   m_d.x = mx radial + 2 p1 mx my + p2 (r^2 + 2 mx^2)
//   m_d.y = my radial + p1 (r^2 + 2 my^2) + 2 p2 mx my
// and the pixel is (fx m_d.x + cx, fy m_d.y + cy). This is OpenCV's model (k1 k2 p1 p2 k3).
#include <Eigen/Core>

#include "camera/camera_options.h"

namespace sp {

class PinholeCamera {
 public:
  PinholeCamera() = default;
  PinholeCamera(const PinholeOptions& intrinsics, int width, int height);

  // Pixel of a camera-frame point (with distortion). z must be > 0.
  Eigen::Vector2d project(const Eigen::Vector3d& p_c) const;
  // Pixel of a camera-frame point ignoring distortion (the undistorted image).
  Eigen::Vector2d project_undistorted(const Eigen::Vector3d& p_c) const;
  // Camera-frame point at depth z (along the optical axis) seen at an undistorted pixel.
  Eigen::Vector3d unproject_undistorted(const Eigen::Vector2d& pixel, double z) const;
  // Camera-frame point at depth z seen at a raw (distorted) pixel.
  Eigen::Vector3d unproject(const Eigen::Vector2d& raw_pixel, double z) const;
  // Raw pixel -> the pixel the same ray has in the undistorted image (Gauss-Newton inverse of the
  // distortion, converged to 1e-12 in normalised coordinates).
  Eigen::Vector2d undistort_point(const Eigen::Vector2d& raw_pixel) const;

  Eigen::Vector2d distort_normalised(const Eigen::Vector2d& m) const;
  Eigen::Vector2d undistort_normalised(const Eigen::Vector2d& m_d) const;

  bool in_image(const Eigen::Vector2d& pixel) const;
  const PinholeOptions& intrinsics() const { return k_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  PinholeOptions k_;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace sp
