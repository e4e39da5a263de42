#pragma once
// Bundle adjustment over keyframe poses and points (local BA): plain structs in, refined values
// and outlier flags out, so the optimiser knows nothing of the map. A problem with at most
// `BaOptions::dense_max_poses` optimised poses (local BA's window, a welding BA, the global BA
// of a map that size) is solved by our own Schur-complement Levenberg-Marquardt with a dense
// reduced system (optim/schur_ba.h), a larger one by Ceres's sparse Schur solver; the same
// residuals, losses, schedule and tolerances either way.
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
  // Problems with at most this many optimised poses are solved by optim/schur_ba.h (a dense
  // reduced system of 6 per pose); larger ones by Ceres (sparse). 0: always Ceres. Measured
  // (bench_optim BM_LocalBa*): ours 5.8x faster at 10 poses, 2.6x at 150, level at 300.
  int dense_max_poses = 200;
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
