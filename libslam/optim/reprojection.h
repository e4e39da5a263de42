#pragma once
// Reprojection residuals with analytic Jacobians (checked against numeric differentiation in
// tests/cpp/optim).
//
// Measured: a keypoint at (u, v) in the undistorted (or rectified) image, and for points with
// depth the right-image coordinate u_R (real stereo, or the virtual right camera of RGB-D).
// Parameters: the pose T_cw (Se3Manifold block, 7 numbers) and the world point X_w (3 numbers).
// In the camera frame p = R_cw X_w + t_cw = (x, y, z); the model is
//   u = fx x / z + cx,   v = fy y / z + cy,   u_R = u - bf / z.
// Residual = (model - measured) / sigma, with sigma = the keypoint's level scale in pixels
// (a feature found on level l is located to about scale^l pixels), so squared residuals are
// chi-square distributed with 2 (mono) or 3 (stereo) degrees of freedom for inliers.
// Jacobians (left perturbation of the pose, see se3_manifold.h):
//   d(u, v, u_R) / d p = [fx/z, 0, -fx x/z^2;  0, fy/z, -fy y/z^2;  fx/z, 0, (-fx x + bf)/z^2]
//   d p / d omega = -[p]x,   d p / d nu = I,   d p / d X_w = R_cw.
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "optim/se3_manifold.h"

namespace sp {

struct ProjectionModel {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double bf = 0;  // fx * baseline; only used by stereo residuals
};

struct Measurement {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double right_u = -1.0;  // < 0: no depth (mono residual)
  double sigma = 1.0;     // [px]
  bool stereo() const { return right_u >= 0.0; }
};

// Predicted measurement and Jacobians of a camera-frame point p (for tests and the optimisers).
// rows = 2 (mono) or 3 (stereo); jacobian_p: rows x 3, row-major.
void project(const ProjectionModel& model, const Eigen::Vector3d& p, int rows, double* prediction, double* jacobian_p);

template <int kRows>
class ReprojectionResidual final : public ceres::SizedCostFunction<kRows, kPoseAmbient, 3> {
 public:
  ReprojectionResidual(const ProjectionModel& model, const Measurement& measurement)
      : model_(model), measurement_(measurement) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  ProjectionModel model_;
  Measurement measurement_;
};

// The same with the point held fixed (pose-only optimisation).
template <int kRows>
class PoseOnlyResidual final : public ceres::SizedCostFunction<kRows, kPoseAmbient> {
 public:
  PoseOnlyResidual(const ProjectionModel& model, const Measurement& measurement, const Eigen::Vector3d& point)
      : model_(model), measurement_(measurement), point_(point) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  ProjectionModel model_;
  Measurement measurement_;
  Eigen::Vector3d point_;
};

// The squared norm of a residual at `parameters`; infinity where it cannot be evaluated (a point
// behind the camera). Used to classify observations as inliers after a solve.
double squared_residual(const ceres::CostFunction& cost, const double* const* parameters);

using MonoResidual = ReprojectionResidual<2>;
using StereoResidual = ReprojectionResidual<3>;
using MonoPoseResidual = PoseOnlyResidual<2>;
using StereoPoseResidual = PoseOnlyResidual<3>;

}  // namespace sp
