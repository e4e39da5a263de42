#pragma once
// The instance motion check (dynamic.motion_check: instances): a masked region whose own features
// agree with the camera's motion is a person (or object) standing still, and once confirmed its
// features are given back to tracking and mapping; when it moves again it is masked again and the
// map points made from it leave the map.
//
// Regions: with the frame's own segmentation (sync, or async on the segmented frame itself), one
// per instance: the masked pixels near it, the better-scored instance first where two overlap, so
// touching people are judged apart (measured: a sitting person the walker passed in front of was
// judged on 186 frames instead of 73). A mask carried from an older frame is split into its
// connected components instead (two touching people are then one region, static only when both
// are). Either way the regions are cut from the mask tracking uses, so every masked feature
// belongs to at most one. A region continues the previous frame's region it overlaps most (IoU >=
// min_track_overlap); several merging into one take the least static state among them; a new
// region is Untested.
//
// Evidence, per frame, by projection (the question tracking asks of a map point): a region's
// points of an earlier frame (features inside the mask with depth, fixed in the world with that
// frame's tracked pose, remembered with their region's track) are projected into the current
// frame with the current pose; a point is found again when a feature of a neighbouring level lies
// within gate_px of the predicted (u, v, u_R) -- RGB-D depth gives u_R as elsewhere -- with a
// descriptor within max_descriptor_distance. A still point is found where it was predicted; a
// moving one is not (its features are elsewhere, and a 2.8 px gate rarely meets another match).
// Found shares depend on repeatability, viewpoint change and pose error as much as on motion, so
// the region's share is divided by the background's at the same baseline (a quarter of the
// features outside the mask, remembered the same way): that ratio is what the thresholds judge.
// Matching by descriptor alone, without the projection, was tried first: across 30 frames a third
// of the matches on a standing person were wrong (residuals > 100 px^2), so a still person rarely
// passed (23 of 209 frames in a sway-free scene; 188 of 209 by projection).
// Two baselines: `baseline_frames` back (5: a person starting to walk at 0.5 m/s is 8 cm away
// after it, so the switch to moving is quick) and `static_baseline_frames` back (30). Moving
// evidence: either ratio below moving_share. Static evidence: both at least static_share. The
// long baseline is there because slow motion hides from the short one: a person swaying 3 cm
// (peak 0.06 m/s) moves 1 cm in 5 frames, inside the gate, but up to 5 cm in a second. The gate is
// the same at every pyramid level (tracking's own chi-square gate scales with the level, 2.1x at
// level 4): with the level-scaled gate the swaying person passed more often and the trajectory got
// worse than with people masked (docs/BENCHMARKS.md, "Motion check"). Why features and not dense
// flow: the features are extracted anyway (in the same pass as those outside the mask), the depth
// gives the test one more dimension, and the cost is a few hundred projections per frame.
//
// Hysteresis: a region is used only after confirm_frames consecutive static frames; a used region
// is masked again after moving_frames consecutive moving frames (a never-used region at once); a
// frame without evidence changes nothing. Until confirmed, a region stays masked.
//
// Used regions are also tested by tracking itself, in the frame that uses them: their matches must
// agree with the pose the features outside the mask give alone (min_agreeing_share). Projection
// judges a region with the frame's final pose, and a person who starts to walk while used pulls
// that pose along (a third of the inliers were on them in the pushed_object scenario): their points
// then seem found where a still point would be, and the switch to moving came 3 to 9 frames late,
// each frame 0.5 deg off. A contradicted region is moving at once.
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/pinhole.h"
#include "core/se3.h"
#include "dynamic/dynamic_options.h"
#include "dynamic/mask_source.h"
#include "feature/measurements.h"
#include "feature/orb_extractor.h"

namespace sp {

// The masked regions of one frame: connected components of its exclusion mask, found at 1/scale
// of the image's resolution (a quarter of the pixels at scale 2; the mask is dilated by several
// pixels anyway, so no region is lost).
struct MaskRegions {
  int scale = 1;
  cv::Mat labels;               // CV_32S at 1/scale: 0 = not masked or too small, r + 1 = region r
  std::vector<int> cells;       // label pixels per region
  std::vector<int> area;        // image pixels per region (cells x scale^2)
  std::vector<cv::Rect> boxes;  // in label pixels
  std::size_t size() const { return area.size(); }
  int at(const cv::Point2f& pixel) const;  // the region at an image pixel, -1 for none
  cv::Rect box(std::size_t r) const;       // in image pixels
};
// Regions of at least `min_area` image pixels (smaller components are left unlabelled).
MaskRegions mask_regions(const cv::Mat& mask, int min_area, int scale = 2);
// One region per instance of a segmentation of this very frame: the masked pixels of `mask` within
// `grow_px` of the instance (its share of the dilation), the better-scored instance first where
// two overlap. Instances smaller than `min_area` image pixels are left unlabelled.
MaskRegions instance_regions(const cv::Mat& mask, const std::vector<Instance>& instances, int grow_px, int min_area,
                             int scale = 2);

enum class RegionState { Untested, Static, Moving };
const char* to_string(RegionState state);

// Keypoints of one keyframe that came from one region (culled if the region turns out to move).
struct KeyframeKeypoints {
  std::size_t map = 0;
  std::int64_t keyframe = -1;
  std::vector<int> keypoints;
};

// One region of a frame, after that frame's evidence.
struct RegionJudgement {
  std::int64_t track = -1;
  std::string label;  // the source instance overlapping it most ("person", "mask 3"); empty: none
  RegionState state = RegionState::Untested;
  bool used = false;  // its features were given to tracking in this frame
  int area = 0;
  std::size_t features = 0;
  // Its points of the frame baseline_frames back projected into view, and found where a still
  // point would be; the same against static_baseline_frames back.
  std::size_t projected = 0, found = 0, projected_long = 0, found_long = 0;
};

struct CheckOutcome {
  std::vector<RegionJudgement> regions;
  double background_found = 0.0, background_found_long = 0.0;  // the yardstick: the background's found share
  std::vector<KeyframeKeypoints> cull;                         // keypoints of regions that turned moving in this frame
  double milliseconds = 0.0;                                   // begin() and finish() of the frame
};

class InstanceMotionCheck {
 public:
  // bf: fx x baseline (the virtual right camera of RGB-D or the stereo rig's).
  // dilation_px: how much the masker grew the instances' masks (dynamic.dilation_px).
  InstanceMotionCheck(const MotionCheckOptions& options, const PinholeCamera& camera, double bf, int dilation_px = 0);

  // Before tracking frame `frame`: its regions continue the previous frame's. `mask`: the frame's
  // exclusion mask (non-zero = masked); `instances`: the segmentation it came from; `own`: that
  // segmentation is of this frame (then each instance is a region, so touching people are judged
  // apart; a mask carried from an older frame is split into its connected components instead).
  void begin(std::size_t frame, const cv::Mat& mask, const std::vector<Instance>& instances, bool own = false);
  const MaskRegions& regions() const { return regions_; }
  const MotionCheckOptions& options() const { return options_; }
  // Whether tracking may use the features of region r of the current frame (confirmed static).
  bool usable(int region) const;
  // A keyframe made from the current frame holds these keypoints of region r.
  void attach(int region, KeyframeKeypoints keypoints);
  // After tracking: the frame's pose (nullopt: not tracked), the features extracted inside its mask
  // and those outside it (the background's agreement is the yardstick), with their depth.
  // `contradicted`: used regions whose matches tracking found to disagree with the background's
  // pose (Tracker::drop_contradicted): moving at once, their keypoints culled. Updates the regions'
  // states.
  CheckOutcome finish(const std::optional<SE3>& T_cw, const FeatureSet& features, const DepthMeasurements& depth,
                      const FeatureSet& background, const DepthMeasurements& background_depth,
                      const std::vector<int>& contradicted = {});

 private:
  struct Track {
    std::int64_t id = -1;
    RegionState state = RegionState::Untested;
    int static_streak = 0, moving_streak = 0;
    std::vector<KeyframeKeypoints> attached;
    std::string label;
  };
  struct Observed {  // a feature of a tracked frame, fixed in the world
    const unsigned char* descriptor = nullptr;
    Eigen::Vector3d X_w = Eigen::Vector3d::Zero();
    int level = 0;
    std::int64_t track = -1;  // the region's track; -1 for the background
  };
  struct Past {
    std::size_t frame = 0;
    cv::Mat descriptors, background_descriptors;  // own the rows the features point into
    std::vector<Observed> features, background;
  };
  struct Agreement {  // of one region's (or the background's) points of an earlier frame with this one
    std::size_t projected = 0, found = 0;
    double share() const { return projected ? static_cast<double>(found) / static_cast<double>(projected) : 0.0; }
  };
  struct Current;  // this frame's features, gridded for the search by projection
  enum class Evidence { None, Static, Moving, Contradicted };
  void continue_tracks();
  const Past* reference(int frames_back) const;  // the newest remembered frame at least that far back
  bool found(const Observed& point, const SE3& T_cw, const Current& current, bool& projected) const;
  // Per region (by index), then the background (last).
  std::vector<Agreement> agreement(const Past* past, const SE3& T_cw, const Current& current) const;
  Evidence evidence(const Agreement& recent, const Agreement& recent_background, const Agreement& long_ago,
                    const Agreement& long_background) const;
  void judge(Evidence evidence, Track& track, RegionJudgement& judgement, CheckOutcome& outcome) const;
  void remember(const SE3& T_wc, const FeatureSet& features, const DepthMeasurements& depth,
                const std::vector<int>& region_of, const FeatureSet& background,
                const DepthMeasurements& background_depth);

  MotionCheckOptions options_;
  PinholeCamera camera_;
  double bf_;
  int dilation_px_;
  std::size_t frame_ = 0;
  double begin_ms_ = 0.0;  // the current frame's begin()
  MaskRegions regions_, previous_regions_;
  std::vector<Track> tracks_, previous_tracks_;
  std::int64_t next_track_ = 0;
  std::deque<Past> history_;
};

}  // namespace sp
