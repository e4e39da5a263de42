#pragma once
// A bundle adjustment over part of a map as plain data (optim/bundle_adjustment.h knows nothing of
// the map): the keyframes optimised, those held fixed, the points and their observations, with the
// (point, keyframe) of each observation for the write-back. Local BA (mapping/local_mapper.h)
// optimises a covisible window; global BA (loop/global_ba.h) every keyframe.
#include <utility>
#include <vector>

#include "map/map.h"
#include "optim/bundle_adjustment.h"

namespace sp {

struct BaProblem {
  std::vector<Id> local_ids, fixed_ids, point_ids;  // ids ascending
  std::vector<BaPose> poses;                        // local_ids first, then fixed_ids
  std::vector<Eigen::Vector3d> points;
  std::vector<BaObservation> observations;
  std::vector<std::pair<Id, Id>> observation_keys;  // (point, keyframe)
};

// Under the map's shared lock: the keyframes `local` (optimised, except the map's first keyframe,
// which anchors the gauge), every point they observe, and the other keyframes that see those
// points, held fixed. `scales`: the pyramid's per-level scales (measurement sigmas).
// `max_fixed` > 0 keeps only that many fixed keyframes: those that see the most of the window's
// points (ties: the older keyframe); the observations of the others are left out. A fixed
// keyframe only pulls on points (its pose does not move), so on a place visited again, where
// every lap's keyframes see the window's points, the cap bounds the residuals without leaving
// any point unconstrained (each is seen by a keyframe of the window). 0: every observer.
BaProblem collect_ba_problem(const Map& map, std::vector<Id> local, const std::vector<double>& scales,
                             std::size_t max_fixed = 0);

// Under the map's exclusive lock: the solved poses of the optimised keyframes and the solved points
// (their statistics updated), the outlier observations removed and points left without any
// erased (local BA; the welding BA of a map merge). Returns the outliers removed.
std::size_t apply_ba_result(const BaProblem& problem, const BaResult& result, Map& map,
                            const std::vector<double>& scales);

}  // namespace sp
