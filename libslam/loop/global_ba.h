#pragma once
// Global bundle adjustment of one map after a loop correction: every keyframe and point, the map's
// first keyframe fixed (optim/bundle_adjustment.h).
//
// It is run in three steps so that it can run beside tracking and local mapping: the problem is
// copied under the map's shared lock, solved without any lock (minutes on a large map must not stall
// tracking), and applied under the exclusive lock. While it was solving, local mapping may have
// added keyframes and points: keyframes the solve did not see follow their spanning-tree parent
// (T_kw' = T_kw T_pw^-1 T_pw', in id order, so a parent is always placed before its children), and
// points it did not see move with the keyframe that placed them. A newer loop aborts a running
// global BA (`abort`): its result is then dropped, since the newer correction supersedes it.
#include <atomic>
#include <vector>

#include "loop/loop_options.h"
#include "map/map.h"
#include "optim/bundle_adjustment.h"
#include "optim/reprojection.h"

namespace sp {

struct GlobalBaReport {
  bool applied = false;  // false: aborted (or nothing to optimise)
  std::size_t keyframes = 0;
  std::size_t points = 0;
  std::size_t observations = 0;
  std::size_t propagated = 0;  // keyframes created during the solve, moved with their parents
  BaSolveStats solver;         // iterations and whether the solve converged
  double solve_ms = 0.0;
  double apply_ms = 0.0;
};

class GlobalBundleAdjuster {
 public:
  GlobalBundleAdjuster(const LoopOptions& options, const ProjectionModel& model, std::vector<double> scales);
  // Takes the map's locks itself (see above); abort may be null.
  GlobalBaReport run(Map& map, const std::atomic<bool>* abort) const;

 private:
  LoopOptions options_;
  ProjectionModel model_;
  std::vector<double> scales_;
};

}  // namespace sp
