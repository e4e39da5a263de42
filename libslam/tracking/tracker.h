#pragma once
// Frame-to-map tracking for RGB-D and rectified stereo.
//
// States: NotInitialized -> Ok -> RecentlyLost -> Lost (-> relocalised, or a new map).
// Per frame: predict the pose with a constant-velocity model and match the last frame's map points
// by projection; if that finds too few, match the reference keyframe's map points by descriptor
// (BoW-guided with a vocabulary, else brute force; ratio test + rotation consistency); optimise the pose (pose-only,
// chi-square schedule); then track the local map (the keyframes that see the matched points and their best covisible
// ones): project its points, match, optimise again. The keyframe decision follows TrackingOptions. A new keyframe gets
// map points for its close features with depth that have none (stereo/RGB-D give depth at once, so there is no
// monocular initialisation).
#include <optional>
#include <set>
#include <vector>

#include "camera/pinhole.h"
#include "core/timing.h"
#include "map/map.h"
#include "optim/reprojection.h"
#include "place/place_options.h"
#include "place/vocabulary.h"
#include "tracking/pose_search.h"
#include "tracking/relocaliser.h"
#include "tracking/tracking_frame.h"
#include "tracking/tracking_options.h"

namespace sp {

enum class TrackingState { NotInitialized, Ok, RecentlyLost, Lost };
const char* to_string(TrackingState state);

// A relocalisation tried on a frame.
struct RelocalisationAttempt {
  bool attempted = false;
  bool success = false;
  std::size_t map = 0;         // the map it succeeded in (or the last one tried)
  std::size_t candidates = 0;  // database candidates, over the maps tried
  std::size_t inliers = 0;     // of the accepted pose, else the best candidate's
  double milliseconds = 0.0;
};

// Where one frame's tracking time went (run.json frames[].times_ms / locks / local_map).
struct TrackTimes {
  double motion_ms = 0.0;                             // motion-model search by projection (both windows)
  double reference_ms = 0.0;                          // reference-keyframe fallback matching
  double local_map_ms = 0.0;                          // collecting the local map and searching it by projection
  double optimise_ms = 0.0;                           // every pose optimisation of the frame
  double update_ms = 0.0;                             // under the exclusive lock: point statistics and the keyframe
  LockTimes shared;                                   // the map's shared lock (estimation)
  LockTimes exclusive;                                // the map's exclusive lock (updating the map)
  std::size_t local_keyframes = 0, local_points = 0;  // the local map searched
};

struct TrackResult {
  TrackingState state = TrackingState::NotInitialized;
  SE3 T_cw = SE3::Identity();                // valid when state == Ok
  std::size_t map = 0;                       // the atlas's active map after this frame
  Id reference = kNoId;                      // the reference keyframe (for the relative pose)
  SE3 T_cr = SE3::Identity();                // the pose relative to it, taken under the map's lock
  Id new_keyframe = kNoId;                   // a keyframe made from this frame
  bool new_map = false;                      // a new map was started with this frame
  std::optional<std::size_t> returned_from;  // relocalised into another map: the map it left
  std::size_t matches = 0;
  std::size_t inliers = 0;
  std::vector<Id> matched;        // when Ok: per keypoint, the map point it tracked (kNoId: none)
  std::vector<Id> local_points;   // when Ok: the local map's points the frame was searched against
  std::vector<int> contradicted;  // regions of TrackingFrame::provisional whose matches disagreed (dropped)
  RelocalisationAttempt relocalisation;
  TrackTimes times;
};

// A link between two maps of the atlas: tracking was in `from` and relocalised into `to` at frame
// `frame` (merging the two arrives with loop closing).
struct MapLink {
  std::size_t from = 0;
  std::size_t to = 0;
  std::size_t frame = 0;
};

class Tracker {
 public:
  // close_depth [m]: features nearer than this get map points when a keyframe is made.
  // vocabulary: null for no place recognition (no relocalisation; reference matching by descriptor).
  Tracker(const TrackingOptions& options, const PlaceOptions& place, const Vocabulary* vocabulary,
          const ProjectionModel& model, const PinholeCamera& camera, double close_depth, std::vector<double> scales);

  // Tracks one frame in the atlas (locks maps as needed). States:
  //   Ok: motion model, else the reference keyframe, then the local map; with more than one map,
  //       every place.other_maps_every frames the older maps are tried first (relocalisation;
  //       not when loop closing merges maps: try_other_maps_while_tracking).
  //   RecentlyLost (after a failed frame): the same, then relocalisation in the active map, else
  //       in the older maps; the motion model still predicts for tracking.motion_model_after_loss
  //       frames.
  //   Lost (RecentlyLost for tracking.lost_after_frames): relocalisation in every map; failing
  //       that, a new map starts from the frame.
  TrackResult track(TrackingFrame frame, Atlas& atlas);
  // The local map's keyframes for a frame whose keypoints matched the points `matched`: those
  // seeing a matched point, most matched points first (ties by id), then their best covisible ones
  // (tracking.local_keyframes each), at most tracking.local_map_keyframes of them. ORB-SLAM caps
  // its local map the same way (80 keyframes) but adds one neighbour per keyframe; measured here,
  // docs/BENCHMARKS.md "Live speed".
  std::set<Id> local_keyframes(const Map& map, const std::vector<Id>& matched) const;
  // The atlas holds loaded maps: the first frames relocalise into them before any map starts.
  // localize: localisation mode (ORB-SLAM's): frames are tracked and relocalised, the maps are
  // not changed (no keyframes, no points, no new map).
  void start_in_loaded_maps(bool localize);
  // Off when loop closing merges maps: a map started after a loss then meets the older maps through
  // merging (its keyframes), not by tracking leaving it for them (a return). On by default.
  void try_other_maps_while_tracking(bool on) { try_other_maps_ = on; }
  const std::vector<MapLink>& links() const { return links_; }

 private:
  bool initialize(TrackingFrame& frame, Map& map, TrackResult& result);
  // Not tracking (lost for good, or before the first map): relocalise anywhere, else start a map.
  void track_without_map(TrackingFrame& frame, Atlas& atlas, TrackResult& result);
  // `prior` (may be null) applies to the motion-model estimate; *prior_used tells whether the
  // estimate came from there (else from the reference keyframe, which the prior does not pull).
  std::size_t initial_pose(TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched, TrackTimes& times,
                           const PosePrior* prior, bool* prior_used) const;
  std::size_t refine_with_local_map(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                                    std::vector<Id>& local, TrackResult& result, const PosePrior* prior) const;
  std::size_t optimise(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                       TrackTimes& times, const PosePrior* prior = nullptr) const;
  // The given-back regions (TrackingFrame::provisional) against the pose of the ordinary matches
  // alone: a region too few of whose matches agree with it is dropped and the pose optimised
  // again without it (result.contradicted names them; result.inliers is updated). Without enough
  // ordinary inliers to judge by (tracking.min_inliers), nothing changes. Returns the inliers.
  std::size_t drop_contradicted(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                                TrackResult& result) const;
  // The constant-velocity prediction as a pose prior (tracking.motion_prior_*), when there is a
  // velocity from the frame just before and the prior is on.
  std::optional<PosePrior> motion_prior(Timestamp stamp) const;
  bool relocalise_into(TrackingFrame& frame, Atlas& atlas, const std::vector<std::size_t>& maps, TrackResult& result);
  // Where a pose was estimated: the reference keyframe's pose then and the map's correction count.
  struct PoseAnchor {
    std::uint64_t corrections = 0;
    Id reference = kNoId;
    SE3 T_rw = SE3::Identity();
  };
  PoseAnchor anchor_of(const Map& map) const;  // under the map's lock, for reference_
  // A loop correction came between estimate and acceptance: the map moved under the estimate, which
  // moves with its reference keyframe (the last pose too, so the motion model stays in one frame).
  SE3 follow_anchor(const PoseAnchor& anchor, const Map& map, const SE3& T_cw);
  void accept(TrackingFrame& frame, Map& map, SE3 T_cw, const std::vector<Id>& matched, const std::vector<Id>& local,
              const PoseAnchor& anchor, TrackResult& result);
  void update_map(TrackingFrame& frame, Map& map, const SE3& T_cw, const std::vector<Id>& matched,
                  const std::vector<Id>& local, TrackResult& result);
  std::size_t match_reference(TrackingFrame& frame, const Map& map, std::vector<Id>& matched) const;
  std::vector<Id> local_points(const Map& map, const std::vector<Id>& matched, TrackTimes& times) const;
  bool need_keyframe(const TrackingFrame& frame, const Map& map, const std::vector<Id>& matched) const;
  // A reference keyframe's point the keyframe ratio counts (tracking.keyframe_reference_weight).
  bool established(const Map& map, const MapPoint& point, bool young_map) const;
  // The share of the image's cells (4 x 4) holding features in which the frame tracked a map point
  // (1 when tracking.keyframe_min_coverage is off).
  double tracked_coverage(const TrackingFrame& frame, const std::vector<Id>& matched) const;
  Id make_keyframe(TrackingFrame& frame, Map& map, const SE3& T_cw, const std::vector<Id>& matched,
                   std::size_t min_new_points);
  void ensure_words(TrackingFrame& frame) const;
  // The constant-velocity prediction for a frame at `stamp`: the last step's motion repeated once
  // per frame since the last good one, or (tracking.motion_model_by_stamps) scaled by the time
  // since then over the last step's duration (frame intervals vary: TUM's fr1 by +-20 %).
  SE3 predicted_pose(Timestamp stamp) const;
  // Under the map's shared lock: a loop correction or global BA moved the map since the last
  // frame; the last pose follows the reference keyframe it was tracked against.
  void follow_corrections(const Map& map);
  // The last frame's matched points and their keypoints' orientations (the motion model's candidates).
  void remember_matches(const TrackingFrame& frame, const std::vector<Id>& matched);
  void remember_reference_pose(const Map& map);

  TrackingOptions options_;
  PlaceOptions place_;
  const Vocabulary* vocabulary_;
  PoseSearch search_;
  Relocaliser relocaliser_;
  double close_depth_;
  TrackingState state_ = TrackingState::NotInitialized;
  bool needs_new_map_ = false;  // lost for good: the next initialisation starts a map
  bool localize_ = false;
  bool try_other_maps_ = true;
  SE3 last_T_cw_ = SE3::Identity();
  SE3 last_T_cr_ = SE3::Identity();  // the last pose relative to the reference keyframe
  std::uint64_t corrections_seen_ = 0;
  std::optional<SE3> velocity_;    // T_last_cw * T_last_cw^-1 of the previous step
  double velocity_seconds_ = 0.0;  // the time that step took [s]
  Timestamp last_stamp_;
  std::vector<Id> last_matched_;
  std::vector<float> last_angles_;  // the keypoint orientation [deg] each of last_matched_ had in the last frame
  Id reference_ = kNoId;
  std::size_t last_keyframe_frame_ = 0;
  int lost_frames_ = 0;
  std::size_t frames_in_map_ = 0;  // frames tracked since the active map became active
  std::vector<MapLink> links_;
};

}  // namespace sp
