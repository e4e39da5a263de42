#include "optim/pose_prior.h"

#include <cmath>

#include "core/error.h"

namespace sp {

namespace {

constexpr double kSmallAngle = 1e-8;  // [rad] below: the series' limit (the identity)

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// The inverse left Jacobian of SO(3) at phi: d log(exp(w) exp(phi)) / d w at w = 0.
Eigen::Matrix3d inverse_left_jacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  if (theta < kSmallAngle) return Eigen::Matrix3d::Identity() - 0.5 * K;
  const double c = 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * K + c * K * K;
}

}  // namespace

PosePriorResidual::PosePriorResidual(const PosePrior& prior)
    : T_pred_inverse_(prior.T_cw.inverse()),
      inverse_sigma_rotation_(prior.sigma_rotation > 0.0 ? 1.0 / prior.sigma_rotation : 0.0),
      inverse_sigma_translation_(prior.sigma_translation > 0.0 ? 1.0 / prior.sigma_translation : 0.0) {
  if (prior.sigma_rotation <= 0.0 || prior.sigma_translation <= 0.0) {
    throw Error("a pose prior needs positive sigmas");
  }
}

bool PosePriorResidual::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const SE3 E = block_to_pose(parameters[0]) * T_pred_inverse_;
  const Eigen::AngleAxisd angle_axis(E.rotation());
  const Eigen::Vector3d rotation = angle_axis.angle() * angle_axis.axis();
  const Eigen::Vector3d translation = E.translation();
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = rotation * inverse_sigma_rotation_;
  r.tail<3>() = translation * inverse_sigma_translation_;
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 6, kPoseAmbient, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.block<3, 3>(0, 0) = inverse_left_jacobian(rotation) * inverse_sigma_rotation_;
    J.block<3, 3>(3, 0) = -skew(translation) * inverse_sigma_translation_;
    J.block<3, 3>(3, 3) = Eigen::Matrix3d::Identity() * inverse_sigma_translation_;
  }
  return true;
}

}  // namespace sp
