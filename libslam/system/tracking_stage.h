#pragma once
// Stage 2 of the pipeline: a prepared frame -> its pose in the atlas's active map, and a keyframe
// for local mapping when tracking makes one. Besides the Tracker it keeps the run's per-frame
// bookkeeping: where each tracked frame sits relative to its reference keyframe (the trajectory
// is written from these at the end, so later map corrections reach every frame), the pose
// history of mask propagation, and which frames became keyframes (a keyframe's own late
// segmentation erases its points on people).
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "dynamic/dynamic_masker.h"
#include "dynamic/motion_check.h"
#include "dynamic/mover_check.h"
#include "dynamic/pose_history.h"
#include "io/frame_view.h"
#include "system/frame_preparation.h"
#include "tracking/tracker.h"

namespace sp {

// A keyframe handed to local mapping.
struct KeyframeJob {
  std::size_t map = 0;
  Id keyframe = kNoId;
  std::size_t frame = 0;
};

// Where a tracked frame is: its pose relative to its reference keyframe in map `map`.
struct FramePlacement {
  Timestamp stamp;
  std::size_t map = 0;
  Id reference = kNoId;
  SE3 T_cr = SE3::Identity();
};

struct TrackedFrame {
  FrameRecord record;
  std::optional<KeyframeJob> keyframe;
  std::optional<FrameView> view;  // when the stage was asked to keep views (keep_views)
};

class TrackingStage {
 public:
  // vocabulary: null without place recognition.
  TrackingStage(const SlamConfig& config, const RunGeometry& geometry, const std::vector<double>& scales,
                const Vocabulary* vocabulary, Atlas& atlas, PoseHistory& poses, DynamicMasker* masker);
  // mapping_queue: keyframes waiting for local mapping (the keyframe policy takes it into account).
  TrackedFrame process(PreparedFrame frame, std::size_t mapping_queue);

  const std::vector<FramePlacement>& placements() const { return placements_; }
  std::size_t tracked() const { return placements_.size(); }
  std::size_t losses() const { return losses_; }
  const std::vector<MapLink>& links() const { return tracker_.links(); }
  void start_in_loaded_maps(bool localize) { tracker_.start_in_loaded_maps(localize); }
  void try_other_maps_while_tracking(bool on) { tracker_.try_other_maps_while_tracking(on); }
  // Every processed frame's TrackedFrame then carries its FrameView; `with_positions`: also the
  // positions of the points it tracked (looked up under the map's shared lock).
  void keep_views(bool with_positions) {
    keep_views_ = true;
    view_positions_ = with_positions;
  }

 private:
  std::size_t erase_late_dynamic(const PreparedFrame& frame);
  // The motion check before tracking: the frame's regions continue the last frame's, and the
  // features of confirmed static ones join the frame's features (their regions, in order).
  std::vector<int> use_static_regions(PreparedFrame& frame);
  // After tracking: the check's evidence; keypoints of regions that turned moving leave the map.
  struct Background {  // the frame's features outside the mask
    const FeatureSet& features;
    const DepthMeasurements& depth;
  };
  MotionCheckRecord finish_check(const PreparedFrame& frame, const TrackResult& result, const Background& background,
                                 const std::vector<int>& used_regions);
  // motion_check: full. Before tracking: the frame's features on the last tracked frame's movers
  // are dropped (returns how many). After it: the frame's movers; the points it tracked on them
  // and the points it sees through leave the map, and so do a keyframe's keypoints on them.
  std::size_t drop_mover_features(TrackingFrame& frame) const;
  cv::Mat carried_to(std::size_t frame) const;  // the carried mover mask in that frame's image
  MoverRecord check_movers(const PreparedFrame& frame, const std::vector<cv::KeyPoint>& keypoints,
                           const TrackResult& result);
  std::size_t erase_points(std::size_t map_index, const std::vector<Id>& points);
  std::vector<PointInView> points_in_view(const TrackResult& result) const;
  void release_awaiting(const PreparedFrame& frame);
  void place(const TrackResult& result, const Timestamp& stamp);
  void complete_view(const TrackResult& result, FrameView& view);
  static void record_times(const TrackTimes& times, FrameRecord& record);
  static void record_relocalisation(const RelocalisationAttempt& attempt, FrameRecord& record);

  Tracker tracker_;
  Atlas& atlas_;
  PoseHistory& poses_;
  DynamicMasker* masker_;
  std::optional<InstanceMotionCheck> check_;  // dynamic.motion_check is not off
  std::optional<MoverCheck> movers_;          // dynamic.motion_check: full
  cv::Mat carried_movers_;                    // the last tracked frame's mover mask
  std::size_t carried_frame_ = 0;             // and that frame
  int carry_margin_px_ = 0;                   // dynamic.movers.carry_margin_px
  std::size_t movers_map_ = 0;                // the map (and its correction count) the check's
  std::uint64_t movers_corrections_ = 0;      // remembered poses are in
  struct KeyframeOfFrame {
    std::size_t map = 0;
    Id keyframe = kNoId;
    std::size_t background = 0;  // its keypoints extracted outside the mask (the rest: regions confirmed static)
  };
  std::map<std::size_t, KeyframeOfFrame> keyframe_of_frame_;  // frame index -> its keyframe
  std::vector<FramePlacement> placements_;
  std::size_t losses_ = 0;
  std::set<std::size_t> awaiting_;  // frames of keyframes (any map) that await their own segmentation
  bool keep_views_ = false;
  bool view_positions_ = false;
};

}  // namespace sp
