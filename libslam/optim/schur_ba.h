#pragma once
// One pass of bundle adjustment over up to a few hundred poses (local BA's window, the welding BA
// of a map merge, the global BA of a map that size):
// Levenberg-Marquardt with Ceres's trust-region schedule and tolerances (optim/trust_region.h)
// on the same residuals (optim/reprojection.h) and Huber losses, each step solved through the
// Schur complement: the points are eliminated block by block (3 x 3) and the reduced system over
// the optimised poses (6 per pose, 60 x 60 for local BA's 10) is dense and solved by LDLT.
//
// Why not Ceres (design choice, docs/architecture.md "Optimisation"): for a window the reduced
// system is small and the time is in per-residual work — Ceres's dynamic-size Schur eliminator
// (our 2- and 3-row residuals mixed), its 7-column pose Jacobians, the problem built again for
// each pass: 5.8x slower for local BA's size (build/tests/bench_optim BM_LocalBa*). Ceres stays
// for larger problems (BaOptions::dense_max_poses: a sparse reduced system pays off from ~300
// poses) and the pose graphs.
//
// An observation whose point is behind its camera at the pass's start stays out of the pass (it
// is an outlier afterwards); a step that would put a point of the pass behind its camera is
// rejected (Ceres's behaviour for a failed evaluation).
#include <atomic>
#include <vector>

#include "core/se3.h"
#include "optim/reprojection.h"

namespace sp {

struct BaObservation;

struct BaPassStats {
  int iterations = 0;       // accepted and rejected steps (as Ceres counts them)
  bool converged = false;   // a tolerance ended the pass (not the cap, nor the stop flag)
  double initial_cost = 0;  // half the (robust) squared error at the start
  double final_cost = 0;
};

struct BaPassSettings {
  int max_iterations = 10;
  double huber_mono = 0.0;    // squared Huber threshold of 2-row residuals; 0: no robust loss
  double huber_stereo = 0.0;  // ... of 3-row residuals
};

// poses / points: refined in place; fixed[i]: pose i is held; outlier[o]: observation o is left out.
BaPassStats schur_ba_pass(std::vector<SE3>& poses, const std::vector<bool>& fixed, std::vector<Eigen::Vector3d>& points,
                          const std::vector<BaObservation>& observations, const std::vector<bool>& outlier,
                          const ProjectionModel& model, const BaPassSettings& settings,
                          const std::atomic<bool>* stop = nullptr);

}  // namespace sp
