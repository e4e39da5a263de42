#pragma once
// Carries the mask of an older frame to the current one (the async policy: a segmentation
// arrives several frames after the frame it was computed on). Measured against each other in
// docs/BENCHMARKS.md ("Mask propagation"); `dense` is the default.
//
// dense: every frame, dense optical flow (DIS, ultrafast preset, at half resolution) from the
//   current frame back to the previous one is computed and kept for the last frames. When a
//   segmentation of frame k arrives at frame j, its mask is pulled through the kept flows of
//   k+1..j (mask_f(x) = mask_f-1(x + backflow_f(x))), and then on, one step per frame. Dense flow
//   follows a person's arms and legs, and the camera's motion, without any model of either; the
//   mask grows by a margin proportional to its age (the flow's error accumulates).
// sparse: corners inside each instance are tracked from the segmented frame into the current one
//   (pyramidal Lucas-Kanade seeded with the camera's rotation when tracking knows it), and a
//   similarity fitted with RANSAC moves the instance's mask; the margin grows with the fit's
//   residual. An instance with too few corners follows the camera's motion (corners outside all
//   masks, or the rotation prior) with the largest margin.
// none: the older mask stays where it was.
// Why flow and not a depth warp with the camera pose: flow follows the person's own motion (a
// pose-and-depth warp moves the mask with the static world only, so a walking person leaves it),
// it needs no depth (stereo gets no dense depth) and no pose before tracking has run.
#include <optional>
#include <vector>

#include <map>
#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include "dynamic/dynamic_options.h"
#include "dynamic/segmentation_scheduler.h"

namespace sp {

struct PropagationOptions {
  int corners_per_instance = 60;     // corners tracked per instance
  int background_corners = 150;      // corners outside all masks (the camera's motion)
  int min_corners = 6;               // fewer tracked corners: the instance follows the camera
  double corner_quality = 0.01;      // goodFeaturesToTrack quality level
  double corner_spacing_px = 5.0;    // minimum distance between corners
  int flow_window_px = 21;           // Lucas-Kanade window
  int flow_levels = 4;               // pyramid levels above the image
  int seeded_flow_levels = 1;        // levels when seeded by the previous frame's estimate
  double ransac_threshold_px = 2.0;  // inlier threshold of the similarity fit
  double margin_per_residual = 2.0;  // margin = this x the median residual of the fit [px]
  int max_margin_px = 40;            // margin cap, and the margin of an instance that only follows the camera
  double max_scale_change = 1.5;     // a fit scaling the mask more (or less than the inverse) is rejected
  double min_inlier_share = 0.5;     // a fit explaining fewer of the tracked corners is rejected
  int dense_downscale = 2;           // dense flow at 1/this of the image resolution
  int dense_preset = cv::DISOpticalFlow::PRESET_ULTRAFAST;  // DIS quality/speed preset
  double dense_margin_per_frame = 2.0;                      // dense: margin [px] per frame of the mask's age
  std::size_t dense_history = 64;  // dense: backward flows kept (longer lags fall back to `none` + max margin)
};

// Rotation homography (pixels of `from_frame` -> pixels of the current frame), when known.
using CameraPrior = std::optional<cv::Matx33d>;

struct PropagatedMask {
  cv::Mat mask;  // CV_8UC1, 255 = dynamic, in the current frame; empty before any segmentation
  std::size_t source_frame = 0;
  int margin_px = 0;  // largest margin of an instance
  bool grown = true;  // false: `mask` is not grown yet, the caller grows it by margin_px (dense)
};

class MaskPropagator {
 public:
  MaskPropagator(MaskPropagation mode, PropagationOptions options = {});
  // Starts over from a new segmentation.
  void reset(FrameSegmentation segmentation);
  bool has_mask() const { return source_.has_value(); }
  std::size_t source_frame() const { return source_ ? source_->frame : 0; }
  // The instances of the segmentation being carried (in its own frame's pixels); empty before any.
  const std::vector<Instance>& source_instances() const;
  // The mask carried to `frame` (grey image `grey`). The segmentation's own frame gets it as is.
  // Called for every frame, in order, mask or not (dense propagation keeps each frame's flow).
  // `prior`: the camera rotation homography from the segmentation's frame to this one, if known.
  PropagatedMask advance(std::size_t frame, const cv::Mat& grey, const CameraPrior& prior = std::nullopt);

 private:
  struct Track {
    std::vector<cv::Point2f> source, current;
    bool guessed = false;  // `current` holds a real estimate (not just the source positions)
  };
  // The similarity transform (2x3) of `track` given the flow result (`moved`/`status` from
  // `offset` on), or empty when it is not trustworthy; its median residual.
  cv::Mat fit(Track& track, const std::vector<cv::Point2f>& moved, const std::vector<unsigned char>& status,
              std::size_t offset, double& residual_px) const;
  Track corners(const cv::Mat& region, int count) const;
  PropagatedMask advance_sparse(const cv::Mat& grey, const CameraPrior& prior);
  PropagatedMask advance_dense(std::size_t frame, const cv::Mat& grey);
  void remember_flow(std::size_t frame, const cv::Mat& grey);

  MaskPropagation mode_;
  PropagationOptions options_;
  std::optional<FrameSegmentation> source_;
  std::vector<cv::Mat> instance_masks_;
  std::vector<Track> tracks_;  // [0] the background (the camera's motion), then one per instance
  std::vector<cv::Mat> source_pyramid_;
  // dense
  cv::Ptr<cv::DISOpticalFlow> dis_;
  cv::Mat previous_small_;
  std::size_t previous_frame_ = 0;
  std::map<std::size_t, cv::Mat> backflow_;  // frame f -> flow from f back to f - 1 (small, CV_32FC2)
  cv::Mat carried_small_;                    // the mask carried to carried_frame_ (small)
  std::size_t carried_frame_ = 0;
  bool carried_valid_ = false;
};

}  // namespace sp
