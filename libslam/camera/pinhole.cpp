#include "camera/pinhole.h"

#include <Eigen/Dense>

namespace sp {

namespace {
constexpr int kMaxUndistortIterations = 30;
constexpr double kUndistortTolerance = 1e-12;  // squared step in normalised coordinates
}  // namespace

PinholeCamera::PinholeCamera(const PinholeOptions& intrinsics, int width, int height)
    : k_(intrinsics), width_(width), height_(height) {}

Eigen::Vector2d PinholeCamera::distort_normalised(const Eigen::Vector2d& m) const {
  const double x = m.x();
  const double y = m.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k_.k1 + r2 * (k_.k2 + r2 * k_.k3));
  return {x * radial + 2.0 * k_.p1 * x * y + k_.p2 * (r2 + 2.0 * x * x),
          y * radial + k_.p1 * (r2 + 2.0 * y * y) + 2.0 * k_.p2 * x * y};
}

Eigen::Vector2d PinholeCamera::undistort_normalised(const Eigen::Vector2d& m_d) const {
  if (!k_.has_distortion()) return m_d;
  // Solve distort(m) = m_d by Gauss-Newton from m = m_d, with the analytic Jacobian of distort().
  Eigen::Vector2d m = m_d;
  for (int i = 0; i < kMaxUndistortIterations; ++i) {
    const double x = m.x();
    const double y = m.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k_.k1 + r2 * (k_.k2 + r2 * k_.k3));
    const double dradial_dr2 = k_.k1 + r2 * (2.0 * k_.k2 + 3.0 * r2 * k_.k3);
    Eigen::Matrix2d J;
    J(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * k_.p1 * y + 6.0 * k_.p2 * x;
    J(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * k_.p1 * x + 2.0 * k_.p2 * y;
    J(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * k_.p1 * x + 2.0 * k_.p2 * y;
    J(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * k_.p1 * y + 2.0 * k_.p2 * x;
    const Eigen::Vector2d step = J.partialPivLu().solve(distort_normalised(m) - m_d);
    m -= step;
    if (step.squaredNorm() < kUndistortTolerance * kUndistortTolerance) break;
  }
  return m;
}

Eigen::Vector2d PinholeCamera::project(const Eigen::Vector3d& p_c) const {
  const Eigen::Vector2d m_d = distort_normalised(p_c.head<2>() / p_c.z());
  return {k_.fx * m_d.x() + k_.cx, k_.fy * m_d.y() + k_.cy};
}

Eigen::Vector2d PinholeCamera::project_undistorted(const Eigen::Vector3d& p_c) const {
  return {k_.fx * p_c.x() / p_c.z() + k_.cx, k_.fy * p_c.y() / p_c.z() + k_.cy};
}

Eigen::Vector3d PinholeCamera::unproject_undistorted(const Eigen::Vector2d& pixel, double z) const {
  return {(pixel.x() - k_.cx) / k_.fx * z, (pixel.y() - k_.cy) / k_.fy * z, z};
}

Eigen::Vector3d PinholeCamera::unproject(const Eigen::Vector2d& raw_pixel, double z) const {
  const Eigen::Vector2d m_d((raw_pixel.x() - k_.cx) / k_.fx, (raw_pixel.y() - k_.cy) / k_.fy);
  const Eigen::Vector2d m = undistort_normalised(m_d);
  return {m.x() * z, m.y() * z, z};
}

Eigen::Vector2d PinholeCamera::undistort_point(const Eigen::Vector2d& raw_pixel) const {
  const Eigen::Vector3d ray = unproject(raw_pixel, 1.0);
  return project_undistorted(ray);
}

bool PinholeCamera::in_image(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= 0.0 && pixel.y() >= 0.0 && pixel.x() < width_ && pixel.y() < height_;
}

}  // namespace sp
