#pragma once
// The instance motion check (dynamic.motion_check: instances): a masked region whose own features
// agree with the camera's motion is a person (or object) standing still, and once confirmed its
// features are given back to tracking and mapping; when it moves again it is masked again and the
// map points made from it leave the map.
//
// Regions: the connected components of the frame's exclusion mask (the dilated, possibly
// propagated union of the instances). One component per instance when instances do not touch; two
// touching people are one region, judged together (static only when both are). Working on the
// mask tracking already uses keeps one mechanism for sync and async masks, YOLO and mask folders.
// A region continues the previous frame's region it overlaps most (IoU >= min_track_overlap);
// several merging into one take the least static state among them; a new region is Untested.
//
// Evidence, per frame, from the features extracted inside the mask (with depth): each is matched by
// descriptor (best within max_descriptor_distance, ratio test) against the masked features of a
// frame `baseline_frames` back, whose world positions were fixed with that frame's tracked pose.
// The earlier world point is projected into the current frame with the current pose; the match is
// consistent when the stereo-style residual (u, v, u_R; RGB-D depth gives u_R as elsewhere) is
// within max_chi2 at the keypoint's level sigma -- the inlier test of tracking itself. Per region,
// with at least min_matches matches, the share of consistent ones is measured against two frames:
// `baseline_frames` back (5: a person starting to walk at 0.5 m/s is 8 cm away after it, so the
// switch to moving is quick) and `static_baseline_frames` back (30). Moving evidence: either share
// below moving_share. Static evidence: both at least static_share. The long baseline is there
// because slow motion hides from the short one: a person swaying 3 cm (peak 0.06 m/s) moves 1 cm
// in 5 frames, inside the threshold, but up to 5 cm in a second; measured on static_people, using
// such a person's features made the trajectory worse than masking them (docs/BENCHMARKS.md,
// "Motion check"), so a landmark must hold still at tracking's own tolerance for a second. Why
// features and not dense flow: the features are extracted anyway, the depth gives the consistency
// test one more dimension, and the cost is a few hundred Hamming distances per frame.
//
// Hysteresis: a region is used only after confirm_frames consecutive static frames; a used region
// is masked again after moving_frames consecutive moving frames (a never-used region at once); a
// frame without evidence changes nothing. Until confirmed, a region stays masked.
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

// The masked regions of one frame: connected components of its exclusion mask.
struct MaskRegions {
  cv::Mat labels;  // CV_32S, 0 = not masked or too small, r + 1 = region r
  std::vector<int> area;
  std::vector<cv::Rect> boxes;
  std::size_t size() const { return area.size(); }
  int at(const cv::Point2f& pixel) const;  // the region at a pixel, -1 for none
};
// Regions of at least `min_area` pixels (smaller components are left unlabelled).
MaskRegions mask_regions(const cv::Mat& mask, int min_area);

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
  std::size_t features = 0, matched = 0, consistent = 0;  // against the frame baseline_frames back
  std::size_t matched_long = 0, consistent_long = 0;      // against the frame static_baseline_frames back
};

struct CheckOutcome {
  std::vector<RegionJudgement> regions;
  std::vector<KeyframeKeypoints> cull;  // keypoints of regions that turned moving in this frame
  double milliseconds = 0.0;
};

class InstanceMotionCheck {
 public:
  // scales: the pyramid's scale per level (a keypoint's sigma); bf: fx x baseline (the virtual
  // right camera of RGB-D or the stereo rig's).
  InstanceMotionCheck(const MotionCheckOptions& options, const PinholeCamera& camera, double bf,
                      std::vector<double> scales);

  // Before tracking frame `frame`: its regions (from `mask`, non-zero = masked) continue the
  // previous frame's; `instances`: the segmentation the mask came from (labels only).
  void begin(std::size_t frame, const cv::Mat& mask, const std::vector<Instance>& instances);
  const MaskRegions& regions() const { return regions_; }
  // Whether tracking may use the features of region r of the current frame (confirmed static).
  bool usable(int region) const;
  // A keyframe made from the current frame holds these keypoints of region r.
  void attach(int region, KeyframeKeypoints keypoints);
  // After tracking: the frame's pose (nullopt: not tracked) and the features extracted inside its
  // mask with their depth. Updates the regions' states.
  CheckOutcome finish(const std::optional<SE3>& T_cw, const FeatureSet& features, const DepthMeasurements& depth);

 private:
  struct Track {
    std::int64_t id = -1;
    RegionState state = RegionState::Untested;
    int static_streak = 0, moving_streak = 0;
    std::vector<KeyframeKeypoints> attached;
    std::string label;
  };
  struct Observed {  // a masked feature of a tracked frame, fixed in the world
    const unsigned char* descriptor = nullptr;
    Eigen::Vector3d X_w = Eigen::Vector3d::Zero();
  };
  struct Past {
    std::size_t frame = 0;
    cv::Mat descriptors;  // owns the rows `features` point into
    std::vector<Observed> features;
  };
  void continue_tracks();
  struct Agreement {  // of one region's features with one earlier frame
    std::size_t matched = 0, consistent = 0;
  };
  enum class Evidence { None, Static, Moving };
  const Past* reference(int frames_back) const;  // the newest remembered frame at least that far back
  std::vector<Agreement> agreement(const Past* past, const SE3& T_cw, const FeatureSet& features,
                                   const DepthMeasurements& depth, const std::vector<int>& region_of) const;
  Evidence evidence(const Agreement& recent, const Agreement& long_ago) const;
  void judge(Evidence evidence, Track& track, RegionJudgement& judgement, CheckOutcome& outcome) const;
  void remember(const SE3& T_wc, const FeatureSet& features, const DepthMeasurements& depth,
                const std::vector<int>& region_of);

  MotionCheckOptions options_;
  PinholeCamera camera_;
  double bf_;
  std::vector<double> scales_;
  std::size_t frame_ = 0;
  MaskRegions regions_, previous_regions_;
  std::vector<Track> tracks_, previous_tracks_;
  std::int64_t next_track_ = 0;
  std::deque<Past> history_;
};

}  // namespace sp
