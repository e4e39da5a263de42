#include "optim/triangulation.h"

#include <Eigen/SVD>

namespace sp {

std::optional<Eigen::Vector3d> triangulate(const SE3& T_c1w, const SE3& T_c2w, const Eigen::Vector2d& x1,
                                           const Eigen::Vector2d& x2) {
  const Eigen::Matrix<double, 3, 4> P1 = T_c1w.matrix().topRows<3>(), P2 = T_c2w.matrix().topRows<3>();
  Eigen::Matrix4d A;
  A.row(0) = x1.x() * P1.row(2) - P1.row(0);
  A.row(1) = x1.y() * P1.row(2) - P1.row(1);
  A.row(2) = x2.x() * P2.row(2) - P2.row(0);
  A.row(3) = x2.y() * P2.row(2) - P2.row(1);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h(3)) < 1e-12) return std::nullopt;
  const Eigen::Vector3d X = h.head<3>() / h(3);
  if ((T_c1w * X).z() <= 0.0 || (T_c2w * X).z() <= 0.0) return std::nullopt;
  return X;
}

double parallax_cosine(const SE3& T_c1w, const SE3& T_c2w, const Eigen::Vector3d& X_w) {
  const Eigen::Vector3d centre1 = T_c1w.inverse().translation(), centre2 = T_c2w.inverse().translation();
  const Eigen::Vector3d a = (X_w - centre1).normalized(), b = (X_w - centre2).normalized();
  return a.dot(b);
}

}  // namespace sp
