#pragma once
// Frame-to-map tracking for RGB-D and rectified stereo.
//
// States: NotInitialized -> Ok -> RecentlyLost -> Lost (-> a new map, NotInitialized again).
// Per frame: predict the pose with a constant-velocity model and match the last frame's map points
// by projection; if that finds too few, match the reference keyframe's map points by descriptor
// (ratio test + rotation consistency); optimise the pose (pose-only, chi-square schedule); then
// track the local map (the keyframes that see the matched points and their best covisible ones):
// project its points, match, optimise again. The keyframe decision follows TrackingOptions.
// A new keyframe gets map points for its close features with depth that have none (stereo/RGB-D
// give depth at once, so there is no monocular initialisation).
#include <optional>
#include <vector>

#include "camera/pinhole.h"
#include "map/map.h"
#include "optim/reprojection.h"
#include "tracking/tracking_options.h"

namespace sp {

enum class TrackingState { NotInitialized, Ok, RecentlyLost, Lost };
const char* to_string(TrackingState state);

struct TrackingFrame {
  std::size_t index = 0;
  Timestamp stamp;
  FeatureSet features;
  DepthMeasurements depth;
  std::size_t mapping_queue = 0;  // keyframes waiting for local mapping when this frame arrived
};

struct TrackResult {
  TrackingState state = TrackingState::NotInitialized;
  SE3 T_cw = SE3::Identity();  // valid when state == Ok
  Id reference = kNoId;        // the reference keyframe (for the relative pose)
  Id new_keyframe = kNoId;     // a keyframe made from this frame
  bool new_map = false;        // a new map was started before this frame
  std::size_t matches = 0;
  std::size_t inliers = 0;
};

class Tracker {
 public:
  // close_depth [m]: features nearer than this get map points when a keyframe is made.
  Tracker(const TrackingOptions& options, const ProjectionModel& model, const PinholeCamera& camera, double close_depth,
          std::vector<double> scales);

  // Tracks one frame against the atlas's active map (locks it as needed).
  TrackResult track(TrackingFrame frame, Atlas& atlas);

 private:
  bool initialize(TrackingFrame& frame, Map& map, TrackResult& result);
  std::size_t estimate_pose(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                            std::vector<Id>& local, TrackResult& result) const;
  void update_map(TrackingFrame& frame, Map& map, const SE3& T_cw, const std::vector<Id>& matched,
                  const std::vector<Id>& local, TrackResult& result);
  std::size_t match_by_projection(const TrackingFrame& frame, const std::vector<Id>& candidates, const Map& map,
                                  const SE3& T_cw, double radius, std::vector<Id>& matched) const;
  std::size_t match_reference(const TrackingFrame& frame, const Map& map, std::vector<Id>& matched) const;
  std::size_t optimize(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched) const;
  std::vector<Id> local_points(const Map& map, const std::vector<Id>& matched) const;
  bool need_keyframe(const TrackingFrame& frame, const Map& map, const std::vector<Id>& matched) const;
  Id make_keyframe(TrackingFrame& frame, Map& map, const SE3& T_cw, const std::vector<Id>& matched,
                   std::size_t min_new_points);

  TrackingOptions options_;
  ProjectionModel model_;
  PinholeCamera camera_;
  double close_depth_;
  std::vector<double> scales_;
  TrackingState state_ = TrackingState::NotInitialized;
  SE3 last_T_cw_ = SE3::Identity();
  std::optional<SE3> velocity_;  // T_last_cw * T_last_cw^-1 of the previous step
  std::vector<Id> last_matched_;
  Id reference_ = kNoId;
  std::size_t last_keyframe_frame_ = 0;
  int lost_frames_ = 0;
};

}  // namespace sp
