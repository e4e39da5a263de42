#pragma once
// Rigid transforms. Convention used across Stillpoint: T_ab maps coordinates in frame b to frame a
// (p_a = T_ab * p_b). So T_cw is the camera-from-world pose that tracking estimates and T_wc its
// inverse, the camera's pose in the world that trajectories store.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace sp {

using SE3 = Eigen::Isometry3d;

// From a translation and a unit quaternion (TUM order on disk: tx ty tz qx qy qz qw).
SE3 se3_from_translation_quaternion(const Eigen::Vector3d& t, const Eigen::Quaterniond& q);

// From 16 numbers (row-major 4x4) or 12 numbers (row-major 3x4, KITTI). The rotation block is
// re-orthonormalised (nearest rotation) so that rounded calibration files stay valid.
SE3 se3_from_row_major(const std::vector<double>& values);

// Row-major 16 numbers.
std::vector<double> se3_to_row_major(const SE3& T);

}  // namespace sp
