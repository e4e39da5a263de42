#pragma once
// The masks tracking extracts features with: a mask source (YOLO or a folder), a scheduler that
// decides when its segmentations arrive (sync: each frame its own; async: the newest finished
// one, computed in its own thread), the propagation of an older mask to the current frame, and
// the configured dilation. Tracking sees only mask_for().
#include <functional>
#include <memory>

#include "dynamic/dynamic_options.h"
#include "dynamic/mask_propagator.h"
#include "dynamic/mask_source.h"
#include "dynamic/segmentation_scheduler.h"
#include "feature/exclusion_mask.h"

namespace sp {

struct FrameMask {
  ExclusionMask mask;         // dilated; empty while no segmentation has arrived
  long source_frame = -1;     // the frame whose segmentation the mask comes from; -1 none
  bool fresh = false;         // a segmentation arrived for this frame
  double segment_ms = 0.0;    // time that segmentation took (when fresh)
  double propagate_ms = 0.0;  // time spent carrying the mask to this frame
  int margin_px = 0;          // propagation margin added (on top of dynamic.dilation_px)
  // When fresh and late: the segmentation's own mask (dilated), in the pixels of `source_frame`.
  cv::Mat source_mask;
  // The instances of that segmentation (their masks in the pixels of `source_frame`).
  std::vector<Instance> instances;
};

class DynamicMasker {
 public:
  // `threaded`: the async policy runs segmentation in its own thread (threaded runs); otherwise
  // it is emulated with dynamic.sequential_lag_frames. Throws ConfigError for a bad source.
  DynamicMasker(const DynamicOptions& options, bool threaded);
  // Test seam: any source (e.g. a fixture computing masks itself).
  DynamicMasker(const DynamicOptions& options, bool threaded, std::unique_ptr<MaskSourceBase> source);
  ~DynamicMasker();

  // `frame.image` is what the source segments; `grey` is the grey image features come from.
  // `prior(from_frame)`: the camera rotation homography from an earlier frame to this one, when
  // tracking knows it (used to carry older masks; may be empty).
  using PriorLookup = std::function<CameraPrior(std::size_t from_frame)>;
  FrameMask mask_for(const FrameImage& frame, const cv::Mat& grey, const PriorLookup& prior = {});
  // Tracking made a keyframe of `frame`: have it segmented before newer frames (async).
  void keep(std::size_t frame) { scheduler_->keep(frame); }

 private:
  DynamicOptions options_;
  std::unique_ptr<MaskSourceBase> source_;
  std::unique_ptr<SegmentationScheduler> scheduler_;
  MaskPropagator propagator_;
};

// nullptr when the `dynamic` section turns masking off.
std::unique_ptr<DynamicMasker> make_dynamic_masker(const DynamicOptions& options, bool threaded);

}  // namespace sp
