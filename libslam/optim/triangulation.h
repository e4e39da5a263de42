#pragma once
// Two-view triangulation by the linear (DLT) method: the point whose projections best satisfy
// x_i ~ [R_i | t_i] X in the least-squares sense of the homogeneous system (SVD).
#include <optional>

#include "core/se3.h"

namespace sp {

// x1, x2: normalised image coordinates ((u - cx)/fx, (v - cy)/fy) in cameras 1 and 2.
// Returns nullopt when the point is not in front of both cameras.
std::optional<Eigen::Vector3d> triangulate(const SE3& T_c1w, const SE3& T_c2w, const Eigen::Vector2d& x1,
                                           const Eigen::Vector2d& x2);

// cos of the angle between the two viewing rays of X_w (parallax); small means ill-conditioned.
double parallax_cosine(const SE3& T_c1w, const SE3& T_c2w, const Eigen::Vector3d& X_w);

}  // namespace sp
