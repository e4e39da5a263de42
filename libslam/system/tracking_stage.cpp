#include "system/tracking_stage.h"

#include <cmath>
#include <map>
#include <mutex>
#include <shared_mutex>

#include <opencv2/imgproc.hpp>

#include "core/stopwatch.h"

namespace sp {

TrackingStage::TrackingStage(const SlamConfig& config, const RunGeometry& geometry, const std::vector<double>& scales,
                             const Vocabulary* vocabulary, Atlas& atlas, PoseHistory& poses, DynamicMasker* masker)
    : tracker_(config.tracking, config.place, vocabulary, geometry.model, geometry.camera, geometry.close_depth,
               scales),
      atlas_(atlas),
      poses_(poses),
      masker_(masker) {
  if (masker && config.dynamic.motion_check != MotionCheckMode::Off) {
    check_.emplace(config.dynamic.check_options, geometry.camera, geometry.model.bf, config.dynamic.dilation_px);
  }
  if (masker && config.dynamic.motion_check == MotionCheckMode::Full) {
    // Stereo depth errs by z^2 / bf per pixel of disparity (at the matching scale).
    const double stereo_noise =
        geometry.rig ? kMoverStereoDisparityErrorPx * kMoverStereoScale / geometry.model.bf : 0.0;
    movers_.emplace(config.dynamic.mover_options, geometry.camera, stereo_noise);
    carry_margin_px_ = config.dynamic.mover_options.carry_margin_px;
  }
}

namespace {

// Appends rows `rows` of `from` (features and their depth) to `to`.
void append_features(const FeatureSet& from, const DepthMeasurements& from_depth, const std::vector<std::size_t>& rows,
                     FeatureSet& to, DepthMeasurements& to_depth) {
  if (rows.empty()) return;
  cv::Mat descriptors(static_cast<int>(to.size() + rows.size()), OrbExtractor::kDescriptorBytes, CV_8UC1);
  if (!to.descriptors.empty()) to.descriptors.copyTo(descriptors.rowRange(0, static_cast<int>(to.size())));
  for (std::size_t j = 0; j < rows.size(); ++j) {
    const std::size_t i = rows[j];
    from.descriptors.row(static_cast<int>(i)).copyTo(descriptors.row(static_cast<int>(to.size() + j)));
  }
  for (std::size_t i : rows) {
    to.keypoints.push_back(from.keypoints[i]);
    to.undistorted.push_back(from.undistorted[i]);
    to_depth.depth.push_back(from_depth.depth[i]);
    to_depth.right_u.push_back(from_depth.right_u[i]);
  }
  to.descriptors = descriptors;
}

bool on_mask(const cv::Mat& mask, const cv::Point2f& pixel) {
  const cv::Point p(cvRound(pixel.x), cvRound(pixel.y));
  return p.x >= 0 && p.y >= 0 && p.x < mask.cols && p.y < mask.rows && mask.at<unsigned char>(p) != 0;
}

}  // namespace

// Moved by the camera's predicted rotation since its frame (the mask propagator's prior) and grown
// by the margin (the translation's parallax and the movers' own motion).
cv::Mat TrackingStage::carried_to(std::size_t frame) const {
  cv::Mat carried = carried_movers_;
  if (const CameraPrior H = poses_.rotation_homography(carried_frame_, frame)) {
    cv::warpPerspective(carried_movers_, carried, cv::Mat(*H), carried_movers_.size(), cv::INTER_NEAREST);
  }
  if (carry_margin_px_ > 0) {
    const int side = 2 * carry_margin_px_ + 1;
    cv::dilate(carried, carried, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(side, side)));
  }
  return carried;
}

std::size_t TrackingStage::drop_mover_features(TrackingFrame& frame) const {
  if (carried_movers_.empty()) return 0;
  const cv::Mat carried = carried_to(frame.index);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < frame.features.size(); ++i) {
    if (!on_mask(carried, frame.features.keypoints[i].pt)) kept.push_back(i);
  }
  const std::size_t dropped = frame.features.size() - kept.size();
  if (dropped == 0) return 0;
  FeatureSet features;
  features.masked_out = frame.features.masked_out;
  features.pyramid = frame.features.pyramid;
  features.descriptors.create(0, OrbExtractor::kDescriptorBytes, CV_8UC1);
  DepthMeasurements depth;
  append_features(frame.features, frame.depth, kept, features, depth);
  frame.features = std::move(features);
  frame.depth = std::move(depth);
  return dropped;
}

std::size_t TrackingStage::erase_points(std::size_t map_index, const std::vector<Id>& points) {
  if (points.empty()) return 0;
  Map& map = atlas_.map(map_index);
  std::unique_lock lock(map.mutex());
  std::size_t erased = 0;
  for (Id id : points) {
    if (!map.point(id)) continue;
    map.erase_point(id);
    ++erased;
  }
  return erased;
}

std::vector<PointInView> TrackingStage::points_in_view(const TrackResult& result) const {
  const Map& map = atlas_.map(result.map);
  std::shared_lock lock(map.mutex());
  std::vector<PointInView> points;
  points.reserve(result.local_points.size());
  std::set<Id> tracked(result.matched.begin(), result.matched.end());
  for (Id id : result.local_points) {
    const MapPoint* point = map.point(id);
    if (!point || tracked.count(id)) continue;  // a point tracked in this frame is seen, not seen through
    points.push_back({static_cast<long long>(id), result.T_cw * point->position});
  }
  return points;
}

MoverRecord TrackingStage::check_movers(const PreparedFrame& frame, const std::vector<cv::KeyPoint>& keypoints,
                                        const TrackResult& result) {
  MoverRecord record;
  if (result.state != TrackingState::Ok) {
    movers_->reset();
    carried_movers_.release();
    return record;
  }
  const std::uint64_t corrections = atlas_.map(result.map).corrections();
  if (result.map != movers_map_ || corrections != movers_corrections_) {
    movers_->reset();  // the remembered poses are in another map, or in this one before it moved
    movers_map_ = result.map;
    movers_corrections_ = corrections;
  }
  const MoverMask movers = movers_->detect(frame.record.index, result.T_cw, frame.mover_depth, frame.mask);
  record.moved_px = movers.moved_px;
  record.regions = movers.regions;
  record.masked_px = movers.masked_px;
  record.moved_share = movers.moved_share;
  carried_movers_ = movers.mask;
  carried_frame_ = frame.record.index;
  std::vector<Id> on_movers;
  std::vector<int> keyframe_keypoints;
  for (std::size_t i = 0; i < keypoints.size() && !movers.mask.empty(); ++i) {
    if (!on_mask(movers.mask, keypoints[i].pt)) continue;
    if (i < result.matched.size() && result.matched[i] != kNoId) on_movers.push_back(result.matched[i]);
    keyframe_keypoints.push_back(static_cast<int>(i));
  }
  if (result.new_keyframe != kNoId && !keyframe_keypoints.empty()) {
    Map& map = atlas_.map(result.map);
    std::unique_lock lock(map.mutex());
    map.mark_keypoints_dynamic(result.new_keyframe, keyframe_keypoints);
    record.keyframe_keypoints = keyframe_keypoints.size();
  }
  record.erased_points = erase_points(result.map, on_movers);
  const std::vector<long long> through = movers_->seen_through(points_in_view(result));
  record.seen_through_points = erase_points(result.map, std::vector<Id>(through.begin(), through.end()));
  return record;
}

std::vector<int> TrackingStage::use_static_regions(PreparedFrame& frame) {
  const bool own = frame.record.mask_frame == static_cast<long>(frame.tracking.index);
  check_->begin(frame.tracking.index, frame.mask, frame.instances, own);
  std::vector<int> used_regions;
  std::vector<std::size_t> rows;
  const FeatureSet& masked = frame.masked_features;
  for (std::size_t i = 0; i < masked.size(); ++i) {
    const int region = check_->regions().at(masked.keypoints[i].pt);
    if (!check_->usable(region)) continue;
    rows.push_back(i);
    used_regions.push_back(region);
  }
  const std::size_t ordinary = frame.tracking.features.size();
  append_features(masked, frame.masked_depth, rows, frame.tracking.features, frame.tracking.depth);
  if (!used_regions.empty()) {
    frame.tracking.provisional.assign(ordinary, -1);
    frame.tracking.provisional.insert(frame.tracking.provisional.end(), used_regions.begin(), used_regions.end());
    frame.tracking.provisional_min_agreeing = check_->options().min_agreeing_share;
  }
  return used_regions;
}

MotionCheckRecord TrackingStage::finish_check(const PreparedFrame& frame, const TrackResult& result,
                                              const Background& background, const std::vector<int>& used_regions) {
  if (result.new_keyframe != kNoId && !used_regions.empty()) {
    std::map<int, std::vector<int>> keypoints_of;  // region -> the keyframe's keypoints from it
    for (std::size_t j = 0; j < used_regions.size(); ++j) {
      keypoints_of[used_regions[j]].push_back(static_cast<int>(background.features.size() + j));
    }
    for (auto& [region, keypoints] : keypoints_of) {
      check_->attach(region, {result.map, result.new_keyframe, std::move(keypoints)});
    }
  }
  const std::optional<SE3> pose = result.state == TrackingState::Ok ? std::optional<SE3>(result.T_cw) : std::nullopt;
  const CheckOutcome outcome = check_->finish(pose, frame.masked_features, frame.masked_depth, background.features,
                                              background.depth, result.contradicted);
  MotionCheckRecord record;
  record.used_features = used_regions.size();
  record.ms = outcome.milliseconds;
  record.background_found = outcome.background_found;
  record.background_found_long = outcome.background_found_long;
  for (const KeyframeKeypoints& cull : outcome.cull) {
    if (cull.map >= atlas_.size()) continue;
    const auto [map_index, keyframe] = atlas_.resolve(cull.map, cull.keyframe);  // maps merged since
    Map& map = atlas_.map(map_index);
    std::unique_lock lock(map.mutex());
    record.culled_points += map.mark_keypoints_dynamic(keyframe, cull.keypoints);
  }
  for (const RegionJudgement& region : outcome.regions) {
    record.regions.push_back({region.track, region.label, to_string(region.state), region.used, region.area,
                              region.features, region.projected, region.found, region.projected_long,
                              region.found_long});
  }
  return record;
}

// A keyframe's own segmentation arrived late: its keypoints on people leave the map (only while
// its map, or the map it was merged into since, is the active one).
std::size_t TrackingStage::erase_late_dynamic(const PreparedFrame& frame) {
  if (frame.late_mask.empty()) return 0;
  const auto it = keyframe_of_frame_.find(static_cast<std::size_t>(frame.late_frame));
  if (it == keyframe_of_frame_.end()) return 0;
  const auto [map_index, keyframe] = atlas_.resolve(it->second.map, it->second.keyframe);
  if (map_index != atlas_.active_index()) return 0;
  Map& map = atlas_.map(map_index);
  std::unique_lock lock(map.mutex());
  return map.mark_dynamic(keyframe, frame.late_mask, it->second.background);
}

// Keyframes whose own segmentation arrived (erase_late_dynamic) or will not arrive any more (a
// newer frame's did) stop awaiting it.
void TrackingStage::release_awaiting(const PreparedFrame& frame) {
  if (frame.late_frame >= 0) awaiting_.erase(static_cast<std::size_t>(frame.late_frame));
  const long newest = frame.record.mask_frame;
  if (awaiting_.empty() || newest < 0 || *awaiting_.begin() >= static_cast<std::size_t>(newest)) return;
  awaiting_.erase(awaiting_.begin(), awaiting_.lower_bound(static_cast<std::size_t>(newest)));
  for (std::size_t m = 0; m < atlas_.size(); ++m) {
    std::unique_lock lock(atlas_.map(m).mutex());
    atlas_.map(m).release_awaiting(static_cast<std::size_t>(newest));
  }
}

void TrackingStage::place(const TrackResult& result, const Timestamp& stamp) {
  FramePlacement placement;
  placement.stamp = stamp;
  placement.map = result.map;
  placement.reference = result.reference;
  placement.T_cr = result.T_cr;  // taken with the estimate, under the map's lock (a loop may move the map since)
  placements_.push_back(placement);
}

void TrackingStage::record_times(const TrackTimes& times, FrameRecord& record) {
  record.motion_ms = times.motion_ms;
  record.reference_ms = times.reference_ms;
  record.local_map_ms = times.local_map_ms;
  record.optimise_ms = times.optimise_ms;
  record.update_ms = times.update_ms;
  record.shared_lock = times.shared;
  record.exclusive_lock = times.exclusive;
  record.local_keyframes = times.local_keyframes;
  record.local_points = times.local_points;
}

void TrackingStage::record_relocalisation(const RelocalisationAttempt& attempt, FrameRecord& record) {
  if (!attempt.attempted) return;
  record.relocalisation =
      RelocalisationRecord{attempt.success, attempt.map, attempt.candidates, attempt.inliers, attempt.milliseconds};
}

void TrackingStage::complete_view(const TrackResult& result, FrameView& view) {
  view.map = result.map;
  view.state = to_string(result.state);
  if (result.state == TrackingState::Ok) view.T_wc = result.T_cw.inverse();
  view.keyframe = result.new_keyframe;
  view.points.assign(view.keypoints.size(), -1);
  for (std::size_t i = 0; i < result.matched.size() && i < view.points.size(); ++i) {
    if (result.matched[i] != kNoId) view.points[i] = static_cast<std::int64_t>(result.matched[i]);
  }
  if (!view_positions_ || result.matched.empty()) return;
  const Map& map = atlas_.map(result.map);
  std::shared_lock lock(map.mutex());
  for (std::int64_t id : view.points) {
    if (id < 0) continue;
    const MapPoint* point = map.point(id);
    view.positions.push_back(point ? point->position : Eigen::Vector3d::Constant(std::nan("")));
  }
}

TrackedFrame TrackingStage::process(PreparedFrame frame, std::size_t mapping_queue) {
  TrackedFrame out;
  FrameRecord& record = out.record;
  record = frame.record;
  record.late_erased = erase_late_dynamic(frame);
  release_awaiting(frame);
  const std::size_t index = frame.tracking.index;
  const Timestamp stamp = frame.tracking.stamp;
  frame.tracking.mapping_queue = mapping_queue;
  const bool frame_mask_pending = frame.tracking.mask_pending;
  const std::size_t dropped_on_movers = movers_ ? drop_mover_features(frame.tracking) : 0;
  const std::size_t background = frame.tracking.features.size();
  // The check's yardstick: the features outside the mask (copies of the headers; appending
  // replaces the frame's descriptor matrix, it does not write into this one).
  const FeatureSet background_features = check_ ? frame.tracking.features : FeatureSet{};
  const DepthMeasurements background_depth = check_ ? frame.tracking.depth : DepthMeasurements{};
  const std::vector<int> used_regions = check_ ? use_static_regions(frame) : std::vector<int>{};
  if (keep_views_) {
    out.view.emplace();
    out.view->index = index;
    out.view->stamp = stamp;
    out.view->keypoints = frame.tracking.features.keypoints;
    out.view->mask = frame.mask;
  }
  const std::vector<cv::KeyPoint> keypoints = movers_ ? frame.tracking.features.keypoints : std::vector<cv::KeyPoint>{};
  const Stopwatch time;
  const TrackResult result = tracker_.track(std::move(frame.tracking), atlas_);
  record.track_ms = time.milliseconds();
  if (check_) {
    record.motion_check = finish_check(frame, result, {background_features, background_depth}, used_regions);
  }
  if (movers_ && record.motion_check) {
    const Stopwatch mover_time;
    MoverRecord movers = check_movers(frame, keypoints, result);
    movers.dropped_features = dropped_on_movers;
    movers.ms = mover_time.milliseconds();
    record.motion_check->ms += movers.ms;
    record.motion_check->movers = movers;
  }
  record_times(result.times, record);
  if (result.new_map) ++losses_;
  record.state = to_string(result.state);
  record.map = result.map;
  record_relocalisation(result.relocalisation, record);
  record.matches = result.matches;
  record.inliers = result.inliers;
  record.keyframe = result.new_keyframe != kNoId;
  if (result.state == TrackingState::Ok) {
    poses_.add(index, result.T_cw);
    place(result, stamp);
  }
  if (out.view) complete_view(result, *out.view);
  if (result.new_keyframe != kNoId) {
    keyframe_of_frame_[index] = {result.map, result.new_keyframe, background};
    if (frame_mask_pending) awaiting_.insert(index);
    if (masker_) masker_->keep(index);
    out.keyframe = KeyframeJob{result.map, result.new_keyframe, index};
  }
  return out;
}

}  // namespace sp
