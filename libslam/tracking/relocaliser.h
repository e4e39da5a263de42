#pragma once
// Relocalisation: where is this frame in a map, with no pose guess? (ORB-SLAM's scheme, written
// from its description.)
//  1. The map's keyframe database gives the keyframes that look like the frame (grouped over
//     covisible keyframes, best group first; place/keyframe_database.h).
//  2. Per candidate: BoW-guided matching of its map points' features to the frame's; with at least
//     place.min_word_matches, PnP-RANSAC (cv::solvePnPRansac, EPnP on minimal sets) from the map
//     points to the frame's undistorted keypoints gives a pose and inliers.
//  3. The pose is optimised (pose-only, robust) from the inliers; then the candidate's local map
//     (its points and those of its best covisible keyframes) is projected with it to find more
//     matches, and the pose optimised again.
//  4. The first candidate with place.min_inliers inliers wins.
// For RGB-D and stereo a 3D-3D alignment (the frame's own depth against the map points) would
// also work; PnP uses every match, with or without depth, and was enough here (docs/BENCHMARKS.md).
#include <vector>

#include "map/map.h"
#include "place/place_options.h"
#include "place/vocabulary.h"
#include "tracking/pose_search.h"

namespace sp {

struct Relocalisation {
  bool success = false;
  SE3 T_cw = SE3::Identity();
  Id keyframe = kNoId;         // the candidate it succeeded with
  std::vector<Id> matched;     // per keypoint: the map point it matched (success only)
  std::size_t candidates = 0;  // candidates the database gave
  std::size_t tried = 0;       // candidates verified
  std::size_t inliers = 0;     // of the accepted pose (or the best candidate's)
};

class Relocaliser {
 public:
  Relocaliser(const PlaceOptions& options, const PoseSearch& search, int local_keyframes);

  // The frame needs its words (TrackingFrame::has_words). Call under the map's shared lock.
  Relocalisation relocalise(const TrackingFrame& frame, const Map& map) const;

 private:
  bool verify(const TrackingFrame& frame, const Map& map, const KeyFrame& candidate, Relocalisation& out) const;
  std::vector<Id> candidate_local_map(const Map& map, const KeyFrame& candidate) const;

  PlaceOptions options_;
  const PoseSearch& search_;
  int local_keyframes_;
};

}  // namespace sp
