#include "dynamic/mask_propagator.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "feature/exclusion_mask.h"

namespace sp {

namespace {

constexpr int kFlowIterations = 30;
constexpr double kFlowEpsilon = 0.01;

cv::Point2f apply(const cv::Mat& A, const cv::Point2f& p) {
  return {static_cast<float>(A.at<double>(0, 0) * p.x + A.at<double>(0, 1) * p.y + A.at<double>(0, 2)),
          static_cast<float>(A.at<double>(1, 0) * p.x + A.at<double>(1, 1) * p.y + A.at<double>(1, 2))};
}

cv::Point2f apply(const cv::Matx33d& H, const cv::Point2f& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1.0);
  return {static_cast<float>(q[0] / q[2]), static_cast<float>(q[1] / q[2])};
}

// `mask` moved by `warp` (2x3 affine or 3x3 homography; empty: unmoved) and grown by `margin`,
// computed only around the moved mask.
cv::Mat move_and_grow(const cv::Mat& mask, const cv::Mat& warp, int margin) {
  cv::Mat moved;
  if (warp.empty()) {
    moved = mask;
  } else if (warp.rows == 2) {
    cv::warpAffine(mask, moved, warp, mask.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  } else {
    cv::warpPerspective(mask, moved, warp, mask.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  }
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
  const cv::Rect box = cv::boundingRect(moved);
  if (box.area() == 0) return out;
  const cv::Rect grown = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
                         cv::Rect(0, 0, mask.cols, mask.rows);
  dilate_disc(moved(grown), margin).copyTo(out(grown));
  return out;
}

}  // namespace

const std::vector<Instance>& MaskPropagator::source_instances() const {
  static const std::vector<Instance> none;
  return source_ ? source_->segmentation.instances : none;
}

MaskPropagator::MaskPropagator(MaskPropagation mode, PropagationOptions options) : mode_(mode), options_(options) {
  if (mode_ == MaskPropagation::Dense) dis_ = cv::DISOpticalFlow::create(options_.dense_preset);
}

namespace {

// `mask` at 1/factor resolution, conservatively (a small pixel is set when any pixel it covers is).
cv::Mat shrink_conservative(const cv::Mat& mask, int factor) {
  cv::Mat area, out;
  cv::resize(mask, area, cv::Size(mask.cols / factor, mask.rows / factor), 0, 0, cv::INTER_AREA);
  cv::compare(area, 0, out, cv::CMP_GT);
  return out;
}

// mask_f(x) = mask_f-1(x + backflow(x)).
cv::Mat pull(const cv::Mat& mask, const cv::Mat& backflow) {
  cv::Mat map(backflow.size(), CV_32FC2);
  for (int y = 0; y < map.rows; ++y) {
    const cv::Vec2f* f = backflow.ptr<cv::Vec2f>(y);
    cv::Vec2f* m = map.ptr<cv::Vec2f>(y);
    for (int x = 0; x < map.cols; ++x)
      m[x] = cv::Vec2f(static_cast<float>(x) + f[x][0], static_cast<float>(y) + f[x][1]);
  }
  cv::Mat out;
  cv::remap(mask, out, map, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  return out;
}

}  // namespace

void MaskPropagator::remember_flow(std::size_t frame, const cv::Mat& grey) {
  cv::Mat small;
  cv::resize(grey, small, cv::Size(grey.cols / options_.dense_downscale, grey.rows / options_.dense_downscale), 0, 0,
             cv::INTER_AREA);
  if (!previous_small_.empty() && previous_frame_ + 1 == frame && previous_small_.size() == small.size()) {
    cv::Mat flow;
    dis_->calc(small, previous_small_, flow);
    backflow_[frame] = flow;
    while (backflow_.size() > options_.dense_history) backflow_.erase(backflow_.begin());
  }
  previous_small_ = small;
  previous_frame_ = frame;
}

PropagatedMask MaskPropagator::advance_dense(std::size_t frame, const cv::Mat& grey) {
  PropagatedMask out;
  out.source_frame = source_->frame;
  if (!carried_valid_) {
    carried_small_ = shrink_conservative(source_->segmentation.dynamic_mask, options_.dense_downscale);
    carried_frame_ = source_->frame;
    carried_valid_ = true;
  }
  bool complete = true;
  for (std::size_t f = carried_frame_ + 1; f <= frame; ++f) {
    const auto it = backflow_.find(f);
    if (it == backflow_.end()) {
      complete = false;  // a frame was skipped or fell out of the history: the mask stays put
      continue;
    }
    carried_small_ = pull(carried_small_, it->second);
  }
  carried_frame_ = frame;
  cv::Mat full;
  cv::resize(carried_small_, full, grey.size(), 0, 0, cv::INTER_NEAREST);
  const double age = static_cast<double>(frame - source_->frame);
  out.margin_px =
      complete ? std::min(options_.max_margin_px, static_cast<int>(std::ceil(options_.dense_margin_per_frame * age)))
               : options_.max_margin_px;
  out.mask = full;
  out.grown = false;  // one distance transform for margin and dilation together (DynamicMasker)
  return out;
}

MaskPropagator::Track MaskPropagator::corners(const cv::Mat& region, int count) const {
  Track track;
  if (cv::countNonZero(region) == 0) return track;
  cv::goodFeaturesToTrack(source_->grey, track.source, count, options_.corner_quality, options_.corner_spacing_px,
                          region);
  track.current = track.source;
  return track;
}

void MaskPropagator::reset(FrameSegmentation segmentation) {
  source_ = std::move(segmentation);
  carried_valid_ = false;
  instance_masks_.clear();
  tracks_.clear();
  source_pyramid_.clear();
  for (const Instance& instance : source_->segmentation.instances) instance_masks_.push_back(instance.mask);
  if (instance_masks_.empty() && cv::countNonZero(source_->segmentation.dynamic_mask) > 0) {
    instance_masks_.push_back(source_->segmentation.dynamic_mask);
  }
  if (mode_ != MaskPropagation::Sparse) return;
  cv::Mat outside;
  cv::bitwise_not(source_->segmentation.dynamic_mask, outside);
  tracks_.push_back(corners(outside, options_.background_corners));  // tracks_[0]: the camera's motion
  // Corners at least half a flow window inside the instance: a window on its outline sees the
  // background too, which the person walks over.
  const int outline = options_.flow_window_px / 2;
  const cv::Mat core = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(outline * 2 + 1, outline * 2 + 1));
  for (const cv::Mat& mask : instance_masks_) {
    cv::Mat inner;
    cv::erode(mask, inner, core);
    Track track = corners(inner, options_.corners_per_instance);
    if (static_cast<int>(track.source.size()) < options_.min_corners)
      track = corners(mask, options_.corners_per_instance);
    tracks_.push_back(std::move(track));
  }
  const cv::Size window(options_.flow_window_px, options_.flow_window_px);
  cv::buildOpticalFlowPyramid(source_->grey, source_pyramid_, window, options_.flow_levels);
}

cv::Mat MaskPropagator::fit(Track& track, const std::vector<cv::Point2f>& moved,
                            const std::vector<unsigned char>& status, std::size_t offset, double& residual_px) const {
  residual_px = 0.0;
  std::vector<cv::Point2f> from, to;
  for (std::size_t i = 0; i < track.source.size(); ++i) {
    if (!status[offset + i]) continue;
    from.push_back(track.source[i]);
    to.push_back(moved[offset + i]);
  }
  if (static_cast<int>(from.size()) < options_.min_corners) return {};
  std::vector<unsigned char> inliers;
  cv::Mat A = cv::estimateAffinePartial2D(from, to, inliers, cv::RANSAC, options_.ransac_threshold_px);
  if (A.empty()) return {};
  const double scale = std::hypot(A.at<double>(0, 0), A.at<double>(1, 0));
  const auto inlier_count = static_cast<double>(std::count(inliers.begin(), inliers.end(), 1));
  if (scale > options_.max_scale_change || scale < 1.0 / options_.max_scale_change ||
      inlier_count < options_.min_inlier_share * static_cast<double>(from.size())) {
    return {};
  }
  std::vector<double> residuals;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const cv::Point2f q = apply(A, from[i]);
    residuals.push_back(std::hypot(q.x - to[i].x, q.y - to[i].y));
  }
  std::nth_element(residuals.begin(), residuals.begin() + static_cast<long>(residuals.size() / 2), residuals.end());
  residual_px = residuals[residuals.size() / 2];
  // The next frame's initial guess: inliers where the flow put them, lost corners and outliers
  // where the fit puts them (so a corner that slipped onto the background does not stay there).
  for (std::size_t i = 0, k = 0; i < track.source.size(); ++i) {
    const bool inlier = status[offset + i] && inliers[k++] != 0;
    track.current[i] = inlier ? moved[offset + i] : apply(A, track.source[i]);
  }
  track.guessed = true;
  return A;
}

PropagatedMask MaskPropagator::advance(std::size_t frame, const cv::Mat& grey, const CameraPrior& prior) {
  if (mode_ == MaskPropagation::Dense) remember_flow(frame, grey);
  PropagatedMask out;
  if (!source_) return out;
  out.source_frame = source_->frame;
  if (frame == source_->frame || mode_ == MaskPropagation::None) {
    out.mask = source_->segmentation.dynamic_mask.clone();
    return out;
  }
  if (mode_ == MaskPropagation::Dense) return advance_dense(frame, grey);
  return advance_sparse(grey, prior);
}

PropagatedMask MaskPropagator::advance_sparse(const cv::Mat& grey, const CameraPrior& prior) {
  PropagatedMask out;
  out.source_frame = source_->frame;
  // One flow computation for every track, from the segmented frame, seeded by the last estimate
  // (or by the camera's rotation the first time).
  std::vector<cv::Point2f> from, guess;
  bool all_guessed = true;
  for (Track& track : tracks_) {
    all_guessed = all_guessed && (track.guessed || track.source.empty());
    for (std::size_t i = 0; i < track.source.size(); ++i) {
      from.push_back(track.source[i]);
      guess.push_back(!track.guessed && prior ? apply(*prior, track.source[i]) : track.current[i]);
    }
  }
  std::vector<unsigned char> status;
  std::vector<cv::Mat> pyramid;
  const cv::Size window(options_.flow_window_px, options_.flow_window_px);
  if (!from.empty()) {
    cv::buildOpticalFlowPyramid(grey, pyramid, window, options_.flow_levels);
    std::vector<float> error;
    // Seeded by the last frame, only the last frame's motion is left to find: fewer levels, whose
    // coarse windows would otherwise mix a person's motion with the background's around it.
    const int levels = all_guessed ? options_.seeded_flow_levels : options_.flow_levels;
    cv::calcOpticalFlowPyrLK(
        source_pyramid_, pyramid, from, guess, status, error, window, levels,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kFlowIterations, kFlowEpsilon),
        cv::OPTFLOW_USE_INITIAL_FLOW);
  }
  std::vector<cv::Mat> motions;
  std::vector<double> residuals;
  std::size_t offset = 0;
  for (Track& track : tracks_) {
    double residual = 0.0;
    motions.push_back(static_cast<int>(track.source.size()) < options_.min_corners
                          ? cv::Mat()
                          : fit(track, guess, status, offset, residual));
    residuals.push_back(residual);
    offset += track.source.size();
  }
  const cv::Mat camera = !motions.empty() && !motions[0].empty() ? motions[0] : prior ? cv::Mat(*prior) : cv::Mat();
  out.mask = cv::Mat::zeros(grey.size(), CV_8UC1);
  for (std::size_t i = 0; i < instance_masks_.size(); ++i) {
    const cv::Mat& own = motions[i + 1];
    // An instance that only follows the camera may have walked anywhere near: the largest margin.
    const int margin = own.empty()
                           ? options_.max_margin_px
                           : std::min(options_.max_margin_px,
                                      static_cast<int>(std::ceil(options_.margin_per_residual * residuals[i + 1])));
    out.mask |= move_and_grow(instance_masks_[i], own.empty() ? camera : own, margin);
    out.margin_px = std::max(out.margin_px, margin);
  }
  return out;
}

}  // namespace sp
