#pragma once
// Loop correction (ORB-SLAM's scheme, written from its papers), applied to one map in one short
// step under the map's exclusive lock, by the loop-closing stage only (DESIGN.md section 3):
//  1. The keyframe K and its covisible neighbours (the current window) are moved by the verified
//     correction, T_iw' = T_iw T_KW^-1 T_KW', and the points they observe with them.
//  2. The points of the candidate's covisible window are projected into the current window and
//     fused: a keypoint without a point gains the observation, a keypoint with another point has it
//     replaced by the candidate side's (older) point. K and the candidate are joined by a loop edge.
//  3. Connections are recomputed; the covisibility links that now join the current window to the
//     rest of the map are the loop's links.
//  4. The essential graph (spanning tree + covisibility edges of at least loop.strong_covisibility
//     + the loop edges of every closure so far + the new loop links) is optimised on SE(3)
//     (loop/pose_graph.h) with the candidate keyframe fixed. Every edge keeps the relative pose it
//     had before the correction except the new loop links, which take the corrected one, so the
//     drift is spread along the loop.
//  5. Every point moves with the keyframe that placed it (the window keyframe that corrected it,
//     else the keyframe that created it).
// Global bundle adjustment follows in its own thread (loop/global_ba.h).
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "camera/pinhole.h"
#include "loop/loop_detector.h"
#include "loop/loop_options.h"
#include "map/map.h"

namespace sp {

struct LoopCorrection {
  Id keyframe = kNoId;
  Id candidate = kNoId;
  std::size_t window = 0;            // keyframes moved with the loop's transform
  std::size_t fused = 0;             // points replaced by the candidate side's
  std::size_t new_observations = 0;  // observations gained from the candidate side
  std::size_t loop_links = 0;        // new covisibility links across the loop
  std::size_t graph_keyframes = 0;   // nodes of the essential graph
  std::size_t graph_edges = 0;
  double translation_m = 0.0;  // the keyframe's correction: camera centre moved by [m]
  double rotation_deg = 0.0;   // ... and rotated by [deg]
};

class LoopCloser {
 public:
  LoopCloser(const LoopOptions& options, const PinholeCamera& camera, std::vector<double> scales);
  // Under the map's exclusive lock. `match` comes from LoopDetector::detect on the same map.
  LoopCorrection correct(const LoopMatch& match, Map& map) const;

  // The steps map merging shares (loop/map_merger.h), with both sides in one map by then:
  // Steps 2 and 3 for the window `window` of match.keyframe (already in place): fusion with the
  // candidate's window, connections, the loop edge; returns the new links across.
  std::set<std::pair<Id, Id>> weld(const LoopMatch& match, const std::set<Id>& window, Map& map,
                                   LoopCorrection& out) const;
  // Steps 4 and 5 with the keyframes `fixed` held; `original`: the poses every edge keeps the
  // relative pose of (except `new_links`, which keep the present one); `corrected_by`: points that
  // move with the given keyframe rather than the one that created them.
  void optimise_essential_graph(Map& map, const std::set<Id>& fixed, const std::map<Id, SE3>& original,
                                const std::set<std::pair<Id, Id>>& new_links, const std::map<Id, Id>& corrected_by,
                                LoopCorrection& out) const;

 private:
  std::size_t fuse_into(Id keyframe, const std::vector<Id>& points, Map& map, LoopCorrection& out) const;
  void fuse_match(Id keyframe, std::size_t keypoint, Id loop_point, Map& map, LoopCorrection& out) const;

  LoopOptions options_;
  PinholeCamera camera_;
  std::vector<double> scales_;
};

// Keyframe poses T_iw before and after a step, and the points that move with each keyframe:
// x' = T_iw'^-1 T_iw x (loop correction, essential graph and global BA all move points this way).
void move_points_with_keyframes(Map& map, const std::map<Id, SE3>& before, const std::map<Id, Id>& reference);

// Every keyframe's pose T_cw, by id.
std::map<Id, SE3> keyframe_poses(const Map& map);

// Per point: the keyframe it moves with (`assigned` first, else the keyframe that created it, else
// its first observer).
std::map<Id, Id> point_references(const Map& map, const std::map<Id, Id>& assigned = {});

}  // namespace sp
