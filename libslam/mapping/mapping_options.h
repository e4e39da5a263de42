#pragma once
// Options of the `mapping` config section (local mapping, mapping/local_mapper.h).
#include <string>

#include "core/options.h"

namespace sp {

struct MappingOptions {
  double min_found_ratio = 0.25;  // recent points found in at most this share of the frames that saw them go
  int min_observations = 3;       // recent points seen by fewer keyframes (2 keyframes after birth) go
  // When > 0, recent points are judged by observation weight instead (Map::observation_weight: 2
  // per keyframe that saw the point with depth, 1 without): 4 keeps a point two keyframes saw with
  // depth (ORB-SLAM's rule). Off by default: docs/BENCHMARKS.md "Point culling by observation weight".
  int min_observation_weight = 0;
  int triangulation_neighbours = 10;    // covisible keyframes searched for new points
  double triangulation_ratio = 0.6;     // descriptor ratio test for triangulation matches
  double max_parallax_cosine = 0.9998;  // rays closer than ~1.1 deg do not triangulate
  int ba_window = 10;                   // keyframes optimised by local BA (the newest covisible ones)
  // Keyframes local BA holds fixed, at most (those seeing most of the window's points; 0: every
  // keyframe that sees them): bounds BA's work on places visited again (mapping/ba_problem.h).
  int ba_max_fixed = 0;
  double redundant_fraction = 0.9;  // keyframe culling: share of redundant points
  int redundant_observers = 3;      // ... seen by at least this many other keyframes

  template <class V>
  void visit(V& v) {
    v("min_found_ratio", min_found_ratio, Spec("found/visible ratio recent points need").range(0.0, 1.0));
    v("min_observations", min_observations, Spec("keyframes a point needs after two keyframes").range(1, 100));
    v("min_observation_weight", min_observation_weight,
      Spec("observation weight a point needs instead (2 per keyframe with depth, 1 without; 0: count keyframes)")
          .range(0, 200));
    v("triangulation_neighbours", triangulation_neighbours, Spec("keyframes searched for new points").range(0, 100));
    v("triangulation_ratio", triangulation_ratio, Spec("ratio test for triangulation matches").range(0.1, 1.0));
    v("max_parallax_cosine", max_parallax_cosine, Spec("largest cosine between rays to triangulate").range(0.0, 1.0));
    v("ba_window", ba_window, Spec("keyframes optimised by local BA").range(1, 100));
    v("ba_max_fixed", ba_max_fixed,
      Spec("keyframes local BA holds fixed, at most (most shared points first; 0: all)").range(0, 1000));
    v("redundant_fraction", redundant_fraction, Spec("share of redundant points to cull a keyframe").range(0.0, 1.0));
    v("redundant_observers", redundant_observers, Spec("other keyframes that make a point redundant").range(1, 100));
  }
  void check(Issues&, const std::string&) const {}
};

}  // namespace sp
