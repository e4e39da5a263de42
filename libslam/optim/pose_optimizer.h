#pragma once
// Pose-only optimisation: the camera pose that best explains where known 3D points were seen.
//
// Solved by a dense 6x6 Levenberg-Marquardt (pose_optimizer.cpp: Ceres's trust-region schedule
// and tolerances, without its per-problem set-up; tests/cpp/optim compares it with Ceres).
// Schedule (named in PoseOptimizerOptions): `rounds` rounds of at most `iterations_per_round`
// Levenberg-Marquardt iterations each. Every residual carries a Huber loss whose threshold is the
// square root of the chi-square 95% quantile of its degrees of freedom (2: 5.991 for mono,
// 3: 7.815 for stereo). After each round every observation is classified by its squared error
// against the same quantile; outliers leave the problem for the next round (and may come back if
// the refined pose explains them). The last round runs without the robust loss. An optional
// prior (optim/pose_prior.h) adds a pull towards a predicted pose to every round. A point behind
// the camera at the start of a round stays out of it (an outlier). The returned rotation is
// orthonormal even when the start was not (an extrapolated prediction).
#include <vector>

#include "core/se3.h"
#include "optim/pose_prior.h"
#include "optim/reprojection.h"

namespace sp {

inline constexpr double kChi2Mono95 = 5.991;    // chi-square, 2 degrees of freedom, 95 %
inline constexpr double kChi2Stereo95 = 7.815;  // chi-square, 3 degrees of freedom, 95 %

struct PoseOptimizerOptions {
  int rounds = 4;
  int iterations_per_round = 10;
  double chi2_mono = kChi2Mono95;
  double chi2_stereo = kChi2Stereo95;
  bool robust_last_round = false;
};

struct PoseObservation {
  Eigen::Vector3d point_w;
  Measurement measurement;
};

struct PoseResult {
  SE3 T_cw = SE3::Identity();
  std::vector<bool> inlier;  // per observation, after the last round
  std::size_t inliers = 0;
};

// Throws Error when there are no observations. prior: null for none.
PoseResult optimize_pose(const SE3& initial_T_cw, const std::vector<PoseObservation>& observations,
                         const ProjectionModel& model, const PoseOptimizerOptions& options = {},
                         const PosePrior* prior = nullptr);

}  // namespace sp
