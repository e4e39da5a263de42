#include "dynamic/dynamic_masker.h"

#include <chrono>

namespace sp {

namespace {
PropagationOptions propagation_options(const DynamicOptions& options) {
  PropagationOptions out;
  out.dense_margin_per_frame = options.async_margin_per_frame;
  return out;
}
}  // namespace

DynamicMasker::DynamicMasker(const DynamicOptions& options, bool threaded)
    : DynamicMasker(options, threaded, make_mask_source(options)) {}

DynamicMasker::DynamicMasker(const DynamicOptions& options, bool threaded, std::unique_ptr<MaskSourceBase> source)
    : options_(options),
      source_(std::move(source)),
      // Sync: every frame has its own mask, nothing to propagate.
      propagator_(options.policy == MaskPolicy::Sync ? MaskPropagation::None : options.propagation,
                  propagation_options(options)) {
  const bool async = options_.policy == MaskPolicy::Async;
  const std::size_t interval = async ? static_cast<std::size_t>(options_.segment_interval_frames) : 1;
  if (async && threaded) {
    scheduler_ = std::make_unique<ThreadedScheduler>(*source_, interval);
  } else {
    const std::size_t lag = async ? static_cast<std::size_t>(options_.sequential_lag_frames) : 0;
    scheduler_ = std::make_unique<LaggedScheduler>(*source_, lag, interval);
  }
}

DynamicMasker::~DynamicMasker() = default;

FrameMask DynamicMasker::mask_for(const FrameImage& frame, const cv::Mat& grey, const PriorLookup& prior) {
  FrameMask out;
  FrameImage offered = frame;
  offered.grey = grey;  // the scheduler keeps it for propagation instead of converting again
  scheduler_->offer(offered);
  if (std::optional<FrameSegmentation> segmentation = scheduler_->take()) {
    out.fresh = true;
    out.segment_ms = segmentation->segmentation.milliseconds;
    if (segmentation->frame != frame.index) {
      out.source_mask = ExclusionMask(segmentation->segmentation.dynamic_mask).dilated(options_.dilation_px).pixels();
    }
    propagator_.reset(std::move(*segmentation));
  }
  const auto started = std::chrono::steady_clock::now();
  const std::size_t source_frame = propagator_.source_frame();
  const bool older = propagator_.has_mask() && source_frame != frame.index;
  const CameraPrior camera = prior && older ? prior(source_frame) : std::nullopt;
  const PropagatedMask carried = propagator_.advance(frame.index, grey, camera);
  if (!propagator_.has_mask()) return out;
  // Growing by a disc of r1 and then of r2 is growing by one of r1 + r2.
  out.mask = ExclusionMask(carried.mask).dilated(options_.dilation_px + (carried.grown ? 0 : carried.margin_px));
  out.propagate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  out.source_frame = static_cast<long>(carried.source_frame);
  out.margin_px = carried.margin_px;
  out.instances = propagator_.source_instances();
  return out;
}

std::unique_ptr<DynamicMasker> make_dynamic_masker(const DynamicOptions& options, bool threaded) {
  if (!options.enabled || options.source == MaskSource::None) return nullptr;
  return std::make_unique<DynamicMasker>(options, threaded);
}

}  // namespace sp
