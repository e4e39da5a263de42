#pragma once
// Map merging (ORB-SLAM3's welding scheme, written from its paper): a keyframe K of map A saw a
// place of map B (LoopDetector::detect_merge; K's verified pose in B's frame gives the transform
// between the two frames). In one step, under both maps' exclusive locks, by the loop-closing stage
// only:
//  1. Frames: the merged map takes the older map's frame, so a run's trajectory keeps the frame of
//     its first map. When B is the older one, A moves into B's frame as a whole (a correction, as a
//     loop's: tracking re-bases on its reference keyframe, work copied before is dropped).
//  2. B's keyframes and points move into A under new ids (Map::absorb); A keeps its ids, so
//     tracking, local mapping and queued keyframes of the active map never see an id change. B is
//     left empty; the atlas records the id map (MapMerge) so frames placed in B are found again.
//  3. Welding: K's window is fused with the candidate's window and joined by a loop edge
//     (LoopCloser::weld); B's spanning tree is re-rooted at the candidate and hung under K.
//  4. Bundle adjustment of the welding window (K, the candidate and their covisible keyframes),
//     the keyframes that see their points held fixed.
//  5. The essential graph of the merged map with the welding window held: the rest of both maps
//     follow the seam with the relative poses they had (loop/loop_closer.h, step 4).
// Global bundle adjustment may follow (loop.global_ba), as after a loop.
#include <vector>

#include "camera/pinhole.h"
#include "loop/loop_closer.h"
#include "loop/loop_detector.h"
#include "loop/loop_options.h"
#include "map/map.h"
#include "optim/reprojection.h"

namespace sp {

struct MergeReport {
  bool merged = false;              // false: the keyframe or the candidate was gone (nothing changed)
  MapRemap remap;                   // the ids B's keyframes and points got in A
  bool moved_into_other = false;    // A moved into B's frame (B is the older map)
  std::size_t keyframes_moved = 0;  // B's keyframes (and points) now in A
  std::size_t points_moved = 0;
  std::size_t welding_keyframes = 0;  // optimised by the welding BA
  std::size_t ba_outliers = 0;        // observations the welding BA removed
  LoopCorrection weld;                // fusion, links, the essential graph; translation/rotation: the frame change
};

class MapMerger {
 public:
  MapMerger(const LoopOptions& options, const ProjectionModel& model, const PinholeCamera& camera,
            std::vector<double> scales);
  // Under the exclusive locks of both maps. `match`: keyframe of `into`, candidate of `from`
  // (LoopDetector::detect_merge); `keep_from_frame`: `from` is the older map (step 1).
  MergeReport merge(const LoopMatch& match, Map& into, Map& from, bool keep_from_frame) const;

 private:
  std::set<Id> welding_window(const Map& map, Id keyframe, Id candidate) const;
  std::size_t welding_ba(Map& map, const std::set<Id>& window) const;

  LoopOptions options_;
  ProjectionModel model_;
  LoopCloser closer_;
  std::vector<double> scales_;
};

}  // namespace sp
