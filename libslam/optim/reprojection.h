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

// The residual of one observation of the world point X at the pose (R, t) = T_cw, and its
// Jacobians in the tangent space (6 columns, rotation first) and by the point (3 columns), each
// only when asked for. False when the point is at or behind the camera (no residual). For our own
// solvers (optim/pose_optimizer.cpp, optim/schur_ba.cpp), which keep R and t as they go.
inline constexpr double kMinResidualDepth = 1e-6;  // [m]

template <int kRows>
bool tangent_residual(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector3d& X,
                      const Measurement& m, const ProjectionModel& model, Eigen::Matrix<double, kRows, 1>& r,
                      Eigen::Matrix<double, kRows, kPoseTangent>* J_pose,
                      Eigen::Matrix<double, kRows, 3>* J_point = nullptr) {
  const Eigen::Vector3d p = R * X + t;
  if (p.z() < kMinResidualDepth) return false;
  double prediction[3];
  Eigen::Matrix<double, kRows, 3, Eigen::RowMajor> J_p;
  const bool jacobians = J_pose || J_point;
  project(model, p, kRows, prediction, jacobians ? J_p.data() : nullptr);
  const double weight = 1.0 / m.sigma;
  r(0) = weight * (prediction[0] - m.uv.x());
  r(1) = weight * (prediction[1] - m.uv.y());
  if constexpr (kRows == 3) r(2) = weight * (prediction[2] - m.right_u);
  if (J_pose) {
    Eigen::Matrix3d minus_skew;
    minus_skew << 0, p.z(), -p.y(), -p.z(), 0, p.x(), p.y(), -p.x(), 0;  // -[p]x
    J_pose->template leftCols<3>() = weight * J_p * minus_skew;
    J_pose->template rightCols<3>() = weight * J_p;
  }
  if (J_point) *J_point = weight * J_p * R;
  return true;
}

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
