#pragma once
// Bundle adjustment over keyframe poses and points (local BA): plain structs in, refined values
// and outlier flags out, so the optimiser knows nothing of the map.
//
// Pass 1 (`first_iterations`) with a Huber loss at sqrt(chi-square 95%); then observations whose
// squared error exceeds the quantile are flagged as outliers and dropped; pass 2
// (`second_iterations`) refines without them and without the robust loss. Fixed keyframes (those
// that see the local points but are not in the local window) anchor the gauge.
#include <atomic>
#include <vector>

#include "optim/pose_optimizer.h"

namespace sp {

struct BaPose {
  SE3 T_cw = SE3::Identity();
  bool fixed = false;
};

struct BaObservation {
  std::size_t pose = 0;
  std::size_t point = 0;
  Measurement measurement;
};

struct BaOptions {
  int first_iterations = 5;
  int second_iterations = 10;
  double chi2_mono = kChi2Mono95;
  double chi2_stereo = kChi2Stereo95;
};

// How the solver's passes ended: a pass that stops at its iteration cap has not converged (its
// result is still the best reached, but a caller that needs a converged map can see it).
struct BaSolveStats {
  int iterations = 0;       // over both passes
  bool converged = false;   // both passes met Ceres' convergence tolerances
  double initial_cost = 0;  // pass 1, robust
  double final_cost = 0;    // pass 2, without the outliers
};

struct BaResult {
  std::vector<SE3> poses;
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> outlier;  // per observation
  BaSolveStats stats;
};

// stop: when given and set (by another thread) the solver ends after the current iteration; the
// values reached so far are returned (local mapping stops BA when a new keyframe is waiting).
BaResult bundle_adjust(const std::vector<BaPose>& poses, const std::vector<Eigen::Vector3d>& points,
                       const std::vector<BaObservation>& observations, const ProjectionModel& model,
                       const BaOptions& options = {}, const std::atomic<bool>* stop = nullptr);

}  // namespace sp
