#pragma once
// A prior on a pose T_cw: the estimate should stay near a predicted pose, by so much per axis.
//
// Tracking uses it with the constant-velocity prediction. Over one frame a hand-held camera's
// velocity changes little, while a pose that only reprojection constrains can slide far along a
// weakly observed direction: when every point lies at a similar depth, rotating the camera and
// moving it sideways by depth x angle moves the image points almost alike (and RGB-D's virtual
// right coordinate hardly at all). On the simulated handheld route such frames were accepted
// 0.1-0.5 m off with 60-140 inliers (docs/BENCHMARKS.md, "Fast handheld motion").
//
// Residual: with E = T_cw * T_pred^-1 = (R_E, t_E), r = [rotvec(R_E) / sigma_rotation,
// t_E / sigma_translation] (6 rows). Jacobian for the left perturbation T_cw <- exp([w, n]) T_cw
// (se3_manifold.h): E <- exp([w, n]) E, so d r_rot / d w = the inverse left Jacobian of SO(3)
// at rotvec(R_E), d t_E / d w = -[t_E]x and d t_E / d n = I.
#include <ceres/sized_cost_function.h>

#include "core/se3.h"
#include "optim/se3_manifold.h"

namespace sp {

struct PosePrior {
  SE3 T_cw = SE3::Identity();      // the predicted pose
  double sigma_rotation = 0.0;     // [rad]
  double sigma_translation = 0.0;  // [m]
};

class PosePriorResidual final : public ceres::SizedCostFunction<6, kPoseAmbient> {
 public:
  explicit PosePriorResidual(const PosePrior& prior);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  SE3 T_pred_inverse_;
  double inverse_sigma_rotation_, inverse_sigma_translation_;
};

}  // namespace sp
