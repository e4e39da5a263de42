#include "optim/se3_manifold.h"

namespace sp {

PoseBlock pose_to_block(const SE3& T_cw) {
  PoseBlock block;
  const Eigen::Quaterniond q(T_cw.linear());
  block << T_cw.translation(), q.x(), q.y(), q.z(), q.w();
  return block;
}

SE3 block_to_pose(const double* block) {
  const Eigen::Quaterniond q(block[6], block[3], block[4], block[5]);
  return se3_from_translation_quaternion(Eigen::Vector3d(block[0], block[1], block[2]), q);
}

SE3 se3_exp(const Eigen::Matrix<double, 6, 1>& delta) {
  const Eigen::Vector3d omega = delta.head<3>();
  const double angle = omega.norm();
  SE3 T = SE3::Identity();
  T.linear() = angle > 0.0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  T.translation() = delta.tail<3>();
  return T;
}

bool Se3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Matrix<double, 6, 1>> d(delta);
  const SE3 result = se3_exp(d) * block_to_pose(x);
  Eigen::Map<PoseBlock> out(x_plus_delta);
  out = pose_to_block(result);
  return true;
}

bool Se3Manifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, kPoseAmbient, kPoseTangent, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.topRows<kPoseTangent>().setIdentity();
  return true;
}

bool Se3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  // delta with exp(delta) * x = y, up to the same first-order translation convention as Plus.
  const SE3 relative = block_to_pose(y) * block_to_pose(x).inverse();
  const Eigen::AngleAxisd axis_angle(relative.linear());
  Eigen::Map<Eigen::Matrix<double, 6, 1>> out(y_minus_x);
  out.head<3>() = axis_angle.angle() * axis_angle.axis();
  out.tail<3>() = relative.translation();
  return true;
}

bool Se3Manifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, kPoseTangent, kPoseAmbient, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.leftCols<kPoseTangent>().setIdentity();
  return true;
}

}  // namespace sp
