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
//      least `redundant_observers` other keyframes at the same or a finer scale is removed, unless
//      it is the only link between its covisible neighbours (Map::neighbours_linked_without):
//      redundancy is judged point by point, and a keyframe whose earlier points are seen by the
//      keyframes before it and whose later points by the keyframes after it is redundant by that
//      test while being the one thing joining the two. ORB-SLAM's culling has no such guard.
// Locking: every search (triangulation's matching and checks with one neighbour, fusion's
// projection into one keyframe, the judgement of one culling candidate, the BA window) runs under
// the map's shared lock, which tracking can hold at the same time; its result is applied under a
// short exclusive lock, re-checked against what changed in between (a keypoint that gained a
// point or was marked dynamic; a candidate that became a loop anchor; a loop correction, after
// which positions of the old frame are dropped). So tracking waits at most for one such step, not
// for a keyframe's whole culling, triangulation and fusion. BA's write-back refreshes the moved
// points' normals and distances; their descriptors only where the views changed (Map).
// Without another thread in between (sequential mode) the results are those of one long section.
#include <atomic>
#include <optional>
#include <vector>

#include "camera/pinhole.h"
#include "core/timing.h"
#include "map/map.h"
#include "mapping/mapping_options.h"
#include "optim/reprojection.h"

namespace sp {

// The size of one local BA (run.json `keyframes[].ba`): what its time grows with.
struct BaSize {
  std::size_t keyframes = 0;  // optimised
  std::size_t fixed = 0;      // keyframes that see the window's points, held fixed
  std::size_t points = 0;
  std::size_t observations = 0;  // residuals
  int iterations = 0;            // solver iterations over both passes
};

struct MappingStats {
  std::size_t culled_points = 0;
  std::size_t new_points = 0;
  std::size_t fused = 0;
  std::size_t ba_outliers = 0;
  std::size_t culled_keyframes = 0;
  double ba_ms = 0.0;  // time in local bundle adjustment
  // time in the other steps (each including its lock waits): recent-point culling, triangulation
  // with the neighbours, fusion, the covisibility update, keyframe culling
  double cull_points_ms = 0.0, triangulate_ms = 0.0, fuse_ms = 0.0, connections_ms = 0.0, cull_keyframes_ms = 0.0;
  BaSize ba;
  LockTimes shared;     // the map's shared lock (the searches, collecting the BA window)
  LockTimes exclusive;  // the map's exclusive lock (applying searches and culling, BA write-back)
  double cpu_ms = 0.0;  // CPU time of the mapping thread for this keyframe
};

class LocalMapper {
 public:
  LocalMapper(const MappingOptions& options, const ProjectionModel& model, const PinholeCamera& camera,
              std::vector<double> scales);
  // stop: raised by the caller when a newer keyframe is waiting; local BA then ends early.
  MappingStats process(Id keyframe, Map& map, const std::atomic<bool>* stop = nullptr);
  // Keyframes culled so far with their pose relative to an anchor keyframe (T_ka = T_kw * T_aw^-1;
  // the anchor: the keyframe sharing most of their points), so frames that referred to them can
  // still be placed.
  const std::map<Id, std::pair<Id, SE3>>& retired() const { return retired_; }

 private:
  // A point triangulated from keypoint `row` of the keyframe and `neighbour_row` of a neighbour.
  struct NewPoint {
    int row = 0, neighbour_row = 0;
    Eigen::Vector3d position;
  };
  std::size_t cull_points(Id keyframe, Map& map);
  // Whether a recent point has been seen enough to stay (mapping.min_observations, or
  // min_observation_weight when set).
  bool established(const Map& map, const MapPoint& point) const;
  // New points from matches between the keyframe's and one neighbour's unmatched features: found
  // under the shared lock (find_new_points), added under the exclusive one.
  std::size_t triangulate_with(Id keyframe, Id neighbour, Map& map, MappingStats& stats);
  std::vector<NewPoint> find_new_points(const KeyFrame& current, const KeyFrame& other) const;
  // Where a match between keypoint i of a and j of b puts a new point, if it passes every check.
  std::optional<Eigen::Vector3d> new_point_position(const KeyFrame& a, int i, const KeyFrame& b, int j) const;
  Eigen::Vector2d normalised(const KeyFrame& k, int i) const;  // keypoint i on the z = 1 plane
  double level_scale(const KeyFrame& k, int i) const;          // scale of keypoint i's pyramid level
  bool reprojects(const KeyFrame& k, int i, const Eigen::Vector3d& X) const;
  std::size_t fuse(Id keyframe, const std::vector<Id>& neighbours, Map& map, MappingStats& stats);
  // Projects `points` into keyframe `target` (shared lock) and fuses what lands on its keypoints
  // (exclusive lock).
  std::size_t fuse_into(Id target, const std::vector<Id>& points, Map& map, MappingStats& stats);
  std::size_t local_ba(Id keyframe, Map& map, const std::atomic<bool>* stop, MappingStats& stats);
  // Each candidate judged under the shared lock (is_redundant), retired under the exclusive one.
  std::size_t cull_keyframes(Id keyframe, Map& map, MappingStats& stats);
  bool is_redundant(Id candidate, const Map& map) const;
  bool retire(Id candidate, Id first, Map& map);

  MappingOptions options_;
  ProjectionModel model_;
  PinholeCamera camera_;
  std::vector<double> scales_;
  std::vector<Id> recent_points_;
  std::map<Id, std::pair<Id, SE3>> retired_;
};

}  // namespace sp
