#pragma once
// Loop detection and geometric verification (ORB-SLAM3's scheme, written from its papers).
//
// For each new keyframe K of a map, after local mapping:
//  1. Candidates: the map's keyframe database (place/keyframe_database.h) is asked for keyframes
//     that look like K, excluding K's covisible neighbourhood and keyframes fewer than
//     loop.min_keyframes older than K, and scoring at least as well as K's weakest covisible
//     neighbour (a place must look more like K than K's own surroundings do).
//  2. Verification of a candidate C: BoW-guided matches between K's and C's map points; a RANSAC
//     similarity S_KC between their 3D points (loop/similarity.h; scale 1 for RGB-D/stereo); then
//     K's pose in C's frame, T_KW' = S_KC T_CW, is refined by a guided search: the points of C's
//     covisible window are projected into K, matched, and the pose optimised (pose-only, robust),
//     twice. Enough inliers (loop.min_inliers) make C verified, if the correction is plausible:
//     K's camera centre may move by at most loop.drift_floor_m + loop.max_drift_ratio x the length
//     of the keyframe path from C to K, in frame order (a drift check ORB-SLAM does not make: two
//     identical rooms pass every appearance and geometry test, but the correction between them is
//     the distance between the rooms, far more than any drift over the path between them).
//  3. Confirmation: the same correction must explain K's covisible neighbours N (their pose
//     T_NW' = T_NW T_KW^-1 T_KW', refined by the same guided search, with loop.confirm_min_inliers).
//     With loop.confirmations of them the loop is detected at once; otherwise C stays pending and the
//     next keyframes (loop.pending_keyframes at most) may confirm it, each carrying the correction
//     forward the same way. A loop is reported for the newest keyframe that verified it.
// Merges (detect_merge): the same three steps with the candidates taken from the databases of the
// atlas's other maps (every keyframe of theirs may be one; no drift check, as there is no path
// between two maps), once the keyframe's own map has loop.merge_min_keyframes keyframes. A merge
// moves a whole map by one keyframe's pose, so its confirmations are stricter: a confirming
// keyframe's pose, refined by the guided search, must stay within loop.merge_confirm_max_m /
// merge_confirm_max_deg of the pose the correction implied (a neighbour that finds a good pose of
// its own somewhere else confirms nothing), and a candidate confirmed by later keyframes is taken
// only on one that matched with loop.min_inliers.
// The verified similarity then relates the two maps' frames (loop/map_merger.h).
// Detection reads the maps under their shared locks only. Masked (dynamic) features never became map
// points or words, so a person seen in two places cannot make two places look alike.
#include <optional>
#include <vector>

#include "loop/loop_options.h"
#include "loop/similarity.h"
#include "map/map.h"
#include "place/place_options.h"
#include "tracking/pose_search.h"

namespace sp {

// A verified loop between keyframe `keyframe` and `candidate` of the same map, or a merge between
// `keyframe` and `candidate` of map `candidate_map`.
struct LoopMatch {
  Id keyframe = kNoId;
  Id candidate = kNoId;
  std::size_t candidate_map = 0;  // merges: the other map (loops: unused)
  std::size_t candidate_frame = 0;
  SE3 T_kc = SE3::Identity();  // keyframe camera from candidate camera (the verified similarity, rigid)
  std::vector<Id> matched;     // per keypoint of `keyframe`: the candidate-side map point it matched
  std::size_t word_matches = 0;
  std::size_t ransac_inliers = 0;
  std::size_t inliers = 0;  // pose inliers after the guided search
  std::size_t confirmations = 0;
  double score = 0.0;  // the candidate's BoW score
};

struct LoopDetection {
  std::size_t candidates = 0;     // database candidates for the keyframe
  std::size_t verified = 0;       // candidates that passed the geometric verification
  std::size_t implausible = 0;    // ... whose correction exceeded the drift allowance
  bool pending = false;           // a verified candidate waits for confirmation
  std::optional<LoopMatch> loop;  // detect: a loop; detect_merge: a merge
};

// Another map of the atlas, for merge detection.
struct OtherMap {
  std::size_t index = 0;
  const Map* map = nullptr;
};

class LoopDetector {
 public:
  LoopDetector(const LoopOptions& options, const PlaceOptions& place, const PoseSearch& search);

  // Under the map's shared lock. `keyframe` is the newest keyframe of `map`.
  LoopDetection detect(Id keyframe, const Map& map);
  // Under the shared locks of `map` and of every map in `others`: whether `keyframe` of `map` sees
  // a place of another map (LoopMatch::candidate_map).
  LoopDetection detect_merge(Id keyframe, const Map& map, const std::vector<OtherMap>& others);
  // A loop was closed at `keyframe`: no detection for the next loop.keyframes_after_loop keyframes.
  void closed_at(Id keyframe);

 private:
  struct Pending {
    LoopMatch match;
    int tried = 0;
  };
  // The keyframe's own map and the map its candidates are in (the same one for loops).
  struct Sides {
    const Map& own;
    const Map& target;
    bool merge = false;  // confirmations must also agree with the correction (merge_confirm_max_*)
  };
  std::optional<LoopMatch> verify(const KeyFrame& k, const Sides& sides, const KeyFrame& candidate, double score) const;
  bool plausible(const KeyFrame& k, const Map& map, const LoopMatch& match) const;
  // Refines T_kw' of `k` (in the target's frame) from the points of the target's window; returns
  // the pose inliers.
  std::size_t guided_search(const KeyFrame& k, const Map& target, const std::vector<Id>& window, SE3& T_kw,
                            std::vector<Id>& matched) const;
  std::vector<Id> window_of(const Map& map, Id candidate) const;
  // Merges: a confirming keyframe's refined pose stays near the pose the correction gave it.
  bool agrees(const SE3& implied, const SE3& refined) const;
  std::size_t confirm_with_neighbours(const KeyFrame& k, const Sides& sides, const LoopMatch& match) const;
  std::optional<LoopMatch> carry_forward(const KeyFrame& k, const Sides& sides, const LoopMatch& pending) const;
  // A pending candidate and the next keyframe: confirmed (returned when `k` is the keyframe that
  // confirmed it, with at least `accept_inliers` pose inliers; fewer keep it pending), still
  // pending, or dropped.
  std::optional<LoopMatch> advance(std::optional<Pending>& pending, const KeyFrame& k, const Sides& sides,
                                   std::size_t accept_inliers, LoopDetection& detection) const;
  // Verifies candidates in turn: the first confirmed one is returned, the first verified but not
  // yet confirmed one becomes `pending`. `check_drift`: loops (the drift allowance applies).
  std::optional<LoopMatch> try_candidates(const KeyFrame& k, const Sides& sides,
                                          const std::vector<PlaceCandidate>& candidates, bool check_drift,
                                          std::optional<Pending>& pending, LoopDetection& detection) const;

  LoopOptions options_;
  PlaceOptions place_;
  const PoseSearch& search_;
  std::optional<Pending> pending_;        // loops
  std::optional<Pending> pending_merge_;  // merges (its match's candidate_map)
  Id quiet_until_ = kNoId;                // no detection for keyframes up to this id (after a loop)
};

}  // namespace sp
