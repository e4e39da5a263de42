#pragma once
// Stage 1 of the pipeline: a decoded dataset frame -> what tracking needs. Stereo pairs are
// rectified (everything, masks included, then happens in the rectified left image); the dynamic
// masker gives the frame's exclusion mask; ORB features are extracted outside it; depth comes from
// the depth image (RGB-D) or from matching the right image's features (stereo). Runs on the
// tracking thread (it reads the pose history tracking writes).
#include <filesystem>
#include <optional>

#include "dynamic/dynamic_masker.h"
#include "dynamic/pose_history.h"
#include "feature/measurements.h"
#include "feature/orb_extractor.h"
#include "feature/stereo_matcher.h"
#include "io/frame_source.h"
#include "io/run_record.h"
#include "system/run_geometry.h"
#include "tracking/tracker.h"

namespace sp {

struct PreparedFrame {
  TrackingFrame tracking;
  FrameRecord record;  // index, stamp, masking fields and the preparation times
  // A keyframe's own segmentation arrived late: its frame and its mask in that frame's pixels
  // (tracking erases the keyframe's points on people).
  long late_frame = -1;
  cv::Mat late_mask;
  cv::Mat mask;  // the frame's exclusion mask (CV_8UC1, non-zero = dynamic); empty without masking
  // dynamic.motion_check on: the features extracted inside the mask (at the background's density)
  // with their depth, and the instances the mask came from (their names label the regions).
  FeatureSet masked_features;
  DepthMeasurements masked_depth;
  std::vector<Instance> instances;
  // dynamic.motion_check: full: the frame's depth [m] at 1/dynamic.movers.scale (CV_32F, 0 = none):
  // the RGB-D image, or block matching of the rectified stereo pair (dynamic/mover_check.h).
  cv::Mat mover_depth;
};

// Stereo depth for the mover check is matched at half resolution; its disparity error there [px].
constexpr int kMoverStereoScale = 2;
constexpr double kMoverStereoDisparityErrorPx = 1.0;

class FramePreparation {
 public:
  // masker may be null (masking off); mask_folder: where --save-masks writes, empty for none.
  FramePreparation(const SlamConfig& config, const RunGeometry& geometry, const OrbExtractor& extractor,
                   const FrameSource& source, DynamicMasker* masker, const PoseHistory& poses,
                   std::filesystem::path mask_folder);
  PreparedFrame process(const Frame& frame) const;

 private:
  void mask(const Frame& frame, const cv::Mat& grey, PreparedFrame& out, ExclusionMask& mask) const;
  DepthMeasurements depth_of(const FeatureSet& features, const Frame& frame, const FeatureSet& right) const;
  FeatureSet extract(const cv::Mat& grey, const ExclusionMask& exclusion, PreparedFrame& out) const;
  cv::Mat mover_depth(const Frame& frame, const cv::Mat& left, const cv::Mat& right) const;

  const RunGeometry& geometry_;
  const OrbExtractor& extractor_;
  const FrameSource& source_;
  DynamicMasker* masker_;
  const PoseHistory& poses_;
  std::filesystem::path mask_folder_;
  DepthModel depth_model_;
  std::optional<StereoMatcher> stereo_matcher_;
  bool hold_late_points_;                    // dynamic.hold_late_points
  bool motion_check_;                        // dynamic.motion_check is not off
  std::optional<MoverCheckOptions> movers_;  // dynamic.motion_check: full
};

}  // namespace sp
