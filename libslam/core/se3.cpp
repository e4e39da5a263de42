#include "core/se3.h"

#include <Eigen/SVD>

#include "core/error.h"

namespace sp {

SE3 se3_from_translation_quaternion(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  SE3 T = SE3::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

SE3 se3_from_row_major(const std::vector<double>& values) {
  if (values.size() != 16 && values.size() != 12) {
    throw Error("a rigid transform needs 12 (3x4) or 16 (4x4) numbers, got " + std::to_string(values.size()));
  }
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = values[static_cast<std::size_t>(r * 4 + c)];
    t(r) = values[static_cast<std::size_t>(r * 4 + 3)];
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d nearest = svd.matrixU() * svd.matrixV().transpose();
  if (nearest.determinant() < 0) {
    throw Error("the rotation block of a rigid transform is a reflection (determinant < 0)");
  }
  SE3 T = SE3::Identity();
  T.linear() = nearest;
  T.translation() = t;
  return T;
}

std::vector<double> se3_to_row_major(const SE3& T) {
  std::vector<double> out(16);
  const Eigen::Matrix4d& M = T.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out[static_cast<std::size_t>(r * 4 + c)] = M(r, c);
  }
  return out;
}

}  // namespace sp
