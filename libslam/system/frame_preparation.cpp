#include "system/frame_preparation.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/stopwatch.h"
#include "dynamic/mover_check.h"
#include "feature/grey_image.h"

namespace sp {

namespace {

StereoMatchOptions stereo_options(const CameraOptions& camera) {
  StereoMatchOptions options;
  options.min_depth = camera.depth_near;
  options.max_depth = camera.depth_far;
  return options;
}

// Block matching of a rectified pair, at half resolution (coarser loses too much disparity), then
// sampled at 1/scale: depth [m], 0 where it found no match.
cv::Mat stereo_depth(const cv::Mat& left, const cv::Mat& right, double bf, int scale, double near, double far) {
  constexpr int kBlock = 9;           // block side [px at the matching scale]
  constexpr int kDisparityStep = 16;  // StereoBM: disparities in multiples of 16, values in 1/16 px
  const int match_scale = std::min(kMoverStereoScale, scale);
  cv::Mat small_left, small_right, disparity;
  cv::resize(left, small_left, cv::Size(left.cols / match_scale, left.rows / match_scale), 0, 0, cv::INTER_AREA);
  cv::resize(right, small_right, small_left.size(), 0, 0, cv::INTER_AREA);
  const double bf_small = bf / match_scale;
  const int wanted = static_cast<int>(std::ceil(bf_small / near));
  const int widest = (small_left.cols / 2 / kDisparityStep) * kDisparityStep;  // keep half the image matchable
  const int disparities =
      std::max(kDisparityStep, std::min(widest, (wanted + kDisparityStep - 1) / kDisparityStep * kDisparityStep));
  cv::Ptr<cv::StereoBM> matcher = cv::StereoBM::create(disparities, kBlock);
  matcher->compute(small_left, small_right, disparity);
  cv::Mat sampled;  // at 1/scale (any scale: nearest sample of the matching scale's disparity)
  cv::resize(disparity, sampled, cv::Size(left.cols / scale, left.rows / scale), 0, 0, cv::INTER_NEAREST);
  cv::Mat depth(sampled.size(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const double d = sampled.at<short>(v, u) / static_cast<double>(kDisparityStep);
      if (d <= 0.0) continue;
      const double z = bf_small / d;
      if (z >= near && z <= far) depth.at<float>(v, u) = static_cast<float>(z);
    }
  }
  return depth;
}

}  // namespace

FramePreparation::FramePreparation(const SlamConfig& config, const RunGeometry& geometry, const OrbExtractor& extractor,
                                   const FrameSource& source, DynamicMasker* masker, const PoseHistory& poses,
                                   std::filesystem::path mask_folder)
    : geometry_(geometry),
      extractor_(extractor),
      source_(source),
      masker_(masker),
      poses_(poses),
      mask_folder_(std::move(mask_folder)),
      depth_model_(DepthModel::from_rgbd(config.camera)),
      hold_late_points_(config.dynamic.hold_late_points),
      motion_check_(config.dynamic.motion_check != MotionCheckMode::Off) {
  if (masker && config.dynamic.motion_check == MotionCheckMode::Full) movers_ = config.dynamic.mover_options;
  if (geometry.rig) stereo_matcher_.emplace(stereo_options(config.camera), geometry.model.bf, extractor.scales());
}

void FramePreparation::mask(const Frame& frame, const cv::Mat& grey, PreparedFrame& out, ExclusionMask& mask) const {
  const Stopwatch time;
  const cv::Mat segmented = geometry_.rig ? geometry_.rig->rectify_left(frame.image) : frame.image;
  const std::filesystem::path& image_file = source_.index().frames[frame.index].primary;
  const FrameMask m = masker_->mask_for({frame.index, image_file, segmented, {}}, grey, [&](std::size_t from) {
    return poses_.rotation_homography(from, frame.index);
  });
  mask = m.mask;
  out.mask = mask.empty() ? cv::Mat() : mask.pixels();
  if (motion_check_) out.instances = m.instances;
  if (!m.source_mask.empty()) {
    out.late_frame = m.source_frame;
    out.late_mask = m.source_mask;
  }
  if (!mask_folder_.empty()) {
    write_mask_png(mask_folder_ / (image_file.stem().string() + ".png"), mask.empty() ? cv::Mat() : mask.pixels(),
                   grey.size());
  }
  FrameRecord& record = out.record;
  record.masked_area = mask.empty() ? 0.0 : mask.excluded_fraction();
  record.mask_frame = m.source_frame;
  record.mask_margin_px = m.margin_px;
  record.segment_ms = m.segment_ms;
  record.mask_ms = time.milliseconds();
}

DepthMeasurements FramePreparation::depth_of(const FeatureSet& features, const Frame& frame,
                                             const FeatureSet& right) const {
  return stereo_matcher_ ? stereo_matcher_->match(features, right)
                         : rgbd_measurements(features, frame.depth, depth_model_);
}

// The features outside the mask and, with the motion check, those inside it in the same pass, at
// the density of those outside: the inside share of the quota is the masked area over the
// unmasked (capped at the whole quota).
FeatureSet FramePreparation::extract(const cv::Mat& grey, const ExclusionMask& exclusion, PreparedFrame& out) const {
  constexpr double kMinUnmasked = 0.05;  // the share's denominator stays finite when a person fills the view
  if (!motion_check_ || exclusion.empty()) return extractor_.extract(grey, exclusion);
  const double masked = exclusion.excluded_fraction();
  auto [outside, inside] = extractor_.extract_both(grey, exclusion, masked / std::max(1.0 - masked, kMinUnmasked));
  out.masked_features = std::move(inside);
  return std::move(outside);
}

cv::Mat FramePreparation::mover_depth(const Frame& frame, const cv::Mat& left, const cv::Mat& right) const {
  if (geometry_.rig) {
    return stereo_depth(left, right, geometry_.model.bf, movers_->scale, depth_model_.near(), depth_model_.far());
  }
  if (frame.depth.empty()) return {};
  return MoverCheck::scaled_depth(frame.depth, depth_model_.factor(), movers_->scale, depth_model_.near(),
                                  depth_model_.far());
}

PreparedFrame FramePreparation::process(const Frame& frame) const {
  PreparedFrame out;
  FrameRecord& record = out.record;
  record.index = frame.index;
  record.stamp = frame.stamp;
  cv::Mat left, right;
  if (geometry_.rig) geometry_.rig->rectify(grey_image(frame.image), grey_image(frame.right), left, right);
  const cv::Mat grey = geometry_.rig ? left : grey_image(frame.image);
  ExclusionMask exclusion;
  if (masker_) mask(frame, grey, out, exclusion);
  TrackingFrame& tracking = out.tracking;
  tracking.index = frame.index;
  tracking.stamp = frame.stamp;
  tracking.mask_pending = hold_late_points_ && masker_ && record.mask_frame >= 0 &&
                          static_cast<std::size_t>(record.mask_frame) < frame.index;
  const Stopwatch extract_time;
  tracking.features = extract(grey, exclusion, out);
  const FeatureSet right_features = geometry_.rig ? extractor_.extract(right) : FeatureSet{};
  record.extract_ms = extract_time.milliseconds();
  const Stopwatch depth_time;
  tracking.depth = depth_of(tracking.features, frame, right_features);
  record.depth_ms = depth_time.milliseconds();
  if (!out.masked_features.keypoints.empty()) {
    const Stopwatch masked_time;
    out.masked_depth = depth_of(out.masked_features, frame, right_features);
    record.masked_depth_ms = masked_time.milliseconds();
  }
  if (movers_) {
    const Stopwatch mover_time;
    out.mover_depth = mover_depth(frame, left, right);
    record.mover_depth_ms = mover_time.milliseconds();
  }
  record.features = tracking.features.size();
  record.masked_corners = tracking.features.masked_out;
  record.with_depth = tracking.depth.matched();
  return out;
}

}  // namespace sp
