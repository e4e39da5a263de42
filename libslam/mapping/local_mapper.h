#pragma once
// Local mapping: what happens to the map after tracking makes a keyframe.
//   1. cull recent points that tracking rarely finds where it expects them (found/visible below
//      `min_found_ratio`) or that too few keyframes see two keyframes after their birth;
//   2. triangulate new points between the keyframe and its best covisible neighbours from
//      features without a map point (descriptor ratio match, parallax, positive depth,
//      reprojection and scale-consistency checks);
//   3. fuse duplicates: the keyframe's points are projected into its neighbours and theirs into
//      it; a point landing on a keypoint that has none gains the observation, one landing on a
//      keypoint with another point is merged with it (the better-observed survives);
//   4. local bundle adjustment over the keyframe, its covisible neighbours and their points, with
//      the other keyframes that see those points held fixed; outlier observations are removed;
//   5. keyframe culling: a local keyframe whose points are (>= `redundant_fraction`) seen by at
//      least `redundant_observers` other keyframes at the same or a finer scale is removed.
// The optimisation runs on a copy taken under a shared lock; results are written back under a
// short exclusive lock, so tracking is blocked only for copies and write-backs.
#include <atomic>
#include <vector>

#include "camera/pinhole.h"
#include "map/map.h"
#include "optim/reprojection.h"

namespace sp {

struct MappingOptions {
  double min_found_ratio = 0.25;     // recent points found in at most this share of the frames that saw them go
  int min_observations = 3;          // recent points seen by fewer keyframes (2 keyframes after birth) go
  int triangulation_neighbours = 10;  // covisible keyframes searched for new points
  double triangulation_ratio = 0.6;  // descriptor ratio test for triangulation matches
  double max_parallax_cosine = 0.9998;  // rays closer than ~1.1 deg do not triangulate
  int ba_window = 10;                // keyframes optimised by local BA (the newest covisible ones)
  double redundant_fraction = 0.9;   // keyframe culling: share of redundant points
  int redundant_observers = 3;       // ... seen by at least this many other keyframes

  template <class V>
  void visit(V& v) {
    v("min_found_ratio", min_found_ratio, Spec("found/visible ratio recent points need").range(0.0, 1.0));
    v("min_observations", min_observations, Spec("keyframes a point needs after two keyframes").range(1, 100));
    v("triangulation_neighbours", triangulation_neighbours, Spec("keyframes searched for new points").range(0, 100));
    v("triangulation_ratio", triangulation_ratio, Spec("ratio test for triangulation matches").range(0.1, 1.0));
    v("max_parallax_cosine", max_parallax_cosine, Spec("largest cosine between rays to triangulate").range(0.0, 1.0));
    v("ba_window", ba_window, Spec("keyframes optimised by local BA").range(1, 100));
    v("redundant_fraction", redundant_fraction, Spec("share of redundant points to cull a keyframe").range(0.0, 1.0));
    v("redundant_observers", redundant_observers, Spec("other keyframes that make a point redundant").range(1, 100));
  }
  void check(Issues&, const std::string&) const {}
};

struct MappingStats {
  std::size_t culled_points = 0;
  std::size_t new_points = 0;
  std::size_t fused = 0;
  std::size_t ba_outliers = 0;
  std::size_t culled_keyframes = 0;
};

class LocalMapper {
 public:
  LocalMapper(const MappingOptions& options, const ProjectionModel& model, const PinholeCamera& camera,
              std::vector<double> scales);
  // stop: raised by the caller when a newer keyframe is waiting; local BA then ends early.
  MappingStats process(Id keyframe, Map& map, const std::atomic<bool>* stop = nullptr);
  // Keyframes culled so far with their pose relative to their parent (T_kp = T_kw * T_pw^-1), so
  // frames that referred to them can still be placed.
  const std::map<Id, std::pair<Id, SE3>>& retired() const { return retired_; }

 private:
  std::size_t cull_points(Id keyframe, Map& map);
  std::size_t triangulate(Id keyframe, Map& map);
  std::size_t fuse(Id keyframe, Map& map);
  std::size_t local_ba(Id keyframe, Map& map, const std::atomic<bool>* stop);
  std::size_t cull_keyframes(Id keyframe, Map& map);

  MappingOptions options_;
  ProjectionModel model_;
  PinholeCamera camera_;
  std::vector<double> scales_;
  std::vector<Id> recent_points_;
  std::map<Id, std::pair<Id, SE3>> retired_;
};

}  // namespace sp
