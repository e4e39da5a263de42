#pragma once
// Poses as Ceres parameter blocks.
//
// A pose T_cw is stored in 7 numbers [tx, ty, tz, qx, qy, qz, qw] (translation, then Eigen's
// quaternion order x y z w). Updates are left perturbations in the tangent space,
//   T_cw <- exp(delta) * T_cw,   delta = [omega (rotation, rad), nu (translation, m)],
// so the derivative of a camera-frame point p_c = R X + t is d p_c / d omega = -[p_c]x and
// d p_c / d nu = I. Residuals write these tangent-space Jacobians into the first 6 columns of their
// 7-column pose Jacobian (the 7th is zero) and Se3Manifold's PlusJacobian is [I_6; 0], so Ceres'
// product of the two is exactly the tangent Jacobian.
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/se3.h"

namespace sp {

inline constexpr int kPoseAmbient = 7;
inline constexpr int kPoseTangent = 6;

using PoseBlock = Eigen::Matrix<double, kPoseAmbient, 1>;

PoseBlock pose_to_block(const SE3& T_cw);
SE3 block_to_pose(const double* block);

// exp of se(3) with the rotation first: [omega, nu] -> T (rotation by Rodrigues; translation nu,
// which is exact for the left perturbation used here to first order and consistent in Plus/Minus).
SE3 se3_exp(const Eigen::Matrix<double, 6, 1>& delta);

class Se3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kPoseAmbient; }
  int TangentSize() const override { return kPoseTangent; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

}  // namespace sp
