#include "optim/reprojection.h"

#include <cmath>

namespace sp {

namespace {

// A Ceres residual on a pose block: tangent_residual (reprojection.h), its 6 pose columns written
// into the block's 7 (the 7th is zero, se3_manifold.h).
template <int kRows>
bool evaluate(const ProjectionModel& model, const Measurement& measurement, const double* pose,
              const Eigen::Vector3d& point, double* residuals, double* pose_jacobian, double* point_jacobian) {
  const SE3 T_cw = block_to_pose(pose);
  Eigen::Matrix<double, kRows, 1> r;
  Eigen::Matrix<double, kRows, kPoseTangent> J_pose;
  Eigen::Matrix<double, kRows, 3> J_point;
  if (!tangent_residual<kRows>(T_cw.linear(), T_cw.translation(), point, measurement, model, r,
                               pose_jacobian ? &J_pose : nullptr, point_jacobian ? &J_point : nullptr)) {
    return false;
  }
  Eigen::Map<Eigen::Matrix<double, kRows, 1>>{residuals} = r;
  if (pose_jacobian) {
    Eigen::Map<Eigen::Matrix<double, kRows, kPoseAmbient, Eigen::RowMajor>> J(pose_jacobian);
    J.template leftCols<kPoseTangent>() = J_pose;
    J.col(kPoseTangent).setZero();
  }
  if (point_jacobian) Eigen::Map<Eigen::Matrix<double, kRows, 3, Eigen::RowMajor>>{point_jacobian} = J_point;
  return true;
}

}  // namespace

void project(const ProjectionModel& model, const Eigen::Vector3d& p, int rows, double* prediction, double* jacobian_p) {
  const double inverse_z = 1.0 / p.z();
  const double u = model.fx * p.x() * inverse_z + model.cx;
  prediction[0] = u;
  prediction[1] = model.fy * p.y() * inverse_z + model.cy;
  if (rows == 3) prediction[2] = u - model.bf * inverse_z;
  if (!jacobian_p) return;
  const double z2 = inverse_z * inverse_z;
  double* J = jacobian_p;
  J[0] = model.fx * inverse_z, J[1] = 0.0, J[2] = -model.fx * p.x() * z2;
  J[3] = 0.0, J[4] = model.fy * inverse_z, J[5] = -model.fy * p.y() * z2;
  if (rows == 3) J[6] = model.fx * inverse_z, J[7] = 0.0, J[8] = (-model.fx * p.x() + model.bf) * z2;
}

template <int kRows>
bool ReprojectionResidual<kRows>::Evaluate(double const* const* parameters, double* residuals,
                                           double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> point(parameters[1]);
  return evaluate<kRows>(model_, measurement_, parameters[0], point, residuals, jacobians ? jacobians[0] : nullptr,
                         jacobians ? jacobians[1] : nullptr);
}

template <int kRows>
bool PoseOnlyResidual<kRows>::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  return evaluate<kRows>(model_, measurement_, parameters[0], point_, residuals, jacobians ? jacobians[0] : nullptr,
                         nullptr);
}

template class ReprojectionResidual<2>;
template class ReprojectionResidual<3>;
template class PoseOnlyResidual<2>;
template class PoseOnlyResidual<3>;

double squared_residual(const ceres::CostFunction& cost, const double* const* parameters) {
  constexpr int kMaxRows = 3;  // stereo residuals have 3 rows, mono 2
  double r[kMaxRows];
  const int rows = cost.num_residuals();
  if (rows > kMaxRows || !cost.Evaluate(parameters, r, nullptr)) return INFINITY;
  double sum = 0.0;
  for (int i = 0; i < rows; ++i) sum += r[i] * r[i];
  return sum;
}

}  // namespace sp
