#include "tracking/tracker.h"

#include <algorithm>
#include <mutex>

#include "core/error.h"
#include "feature/matcher.h"
#include "map/projection.h"
#include "optim/pose_optimizer.h"

namespace sp {

namespace {

constexpr double kMinViewingCosine = 0.5;  // a point seen at more than 60 deg off its normal is skipped
constexpr double kDistanceMargin = 0.8;    // scale-invariance range widened by 20 % each way
constexpr double kReferenceRatio = 0.7;    // descriptor ratio test against the reference keyframe
constexpr double kWiderRadius = 2.0;       // second motion-model try with a wider window
constexpr std::size_t kMinTrackedForKeyframe = 15;

}  // namespace

const char* to_string(TrackingState state) {
  switch (state) {
    case TrackingState::NotInitialized:
      return "NOT_INITIALIZED";
    case TrackingState::Ok:
      return "OK";
    case TrackingState::RecentlyLost:
      return "RECENTLY_LOST";
    case TrackingState::Lost:
      return "LOST";
  }
  return "?";
}

Tracker::Tracker(const TrackingOptions& options, const ProjectionModel& model, const PinholeCamera& camera,
                 double close_depth, std::vector<double> scales)
    : options_(options), model_(model), camera_(camera), close_depth_(close_depth), scales_(std::move(scales)) {
  if (scales_.empty()) throw Error("tracking needs the pyramid scales");
}

std::size_t Tracker::match_by_projection(const TrackingFrame& frame, const std::vector<Id>& candidates, const Map& map,
                                         const SE3& T_cw, double radius, std::vector<Id>& matched) const {
  std::vector<bool> taken(matched.size(), false);
  std::vector<Id> already;
  for (std::size_t i = 0; i < matched.size(); ++i) {
    if (matched[i] != kNoId) {
      taken[i] = true;
      already.push_back(matched[i]);
    }
  }
  std::sort(already.begin(), already.end());
  std::vector<ProjectedPoint> projected;
  std::vector<Id> ids;
  const Eigen::Vector3d centre = T_cw.inverse().translation();
  const ProjectionFilter filter{kDistanceMargin, kMinViewingCosine};
  for (Id id : candidates) {
    if (std::binary_search(already.begin(), already.end(), id)) continue;
    const MapPoint* p = map.point(id);
    if (!p) continue;
    if (const auto point = project_map_point(*p, T_cw, centre, camera_, scales_, filter)) {
      projected.push_back(*point);
      ids.push_back(id);
    }
  }
  if (projected.empty()) return 0;
  const KeypointGrid grid = keypoint_grid(frame.features, cv::Size(camera_.width(), camera_.height()));
  ProjectionSearchOptions search;
  search.radius = radius;
  std::size_t added = 0;
  for (const Match& m : search_by_projection(projected, frame.features, grid, scales_, search)) {
    if (taken[static_cast<std::size_t>(m.train)]) continue;
    matched[static_cast<std::size_t>(m.train)] = ids[static_cast<std::size_t>(m.query)];
    ++added;
  }
  return added;
}

std::size_t Tracker::match_reference(const TrackingFrame& frame, const Map& map, std::vector<Id>& matched) const {
  const KeyFrame* reference = map.keyframe(reference_);
  if (!reference) return 0;
  std::vector<int> rows;
  for (std::size_t i = 0; i < reference->points.size(); ++i) {
    if (reference->points[i] != kNoId && map.point(reference->points[i])) rows.push_back(static_cast<int>(i));
  }
  if (rows.empty()) return 0;
  const cv::Mat descriptors = descriptor_rows(reference->features.descriptors, rows);
  std::vector<cv::KeyPoint> keypoints;
  keypoints.reserve(rows.size());
  for (int row : rows) keypoints.push_back(reference->features.keypoints[static_cast<std::size_t>(row)]);
  std::vector<Match> matches = match_ratio(frame.features.descriptors, descriptors, kReferenceRatio);
  matches = filter_by_rotation(matches, frame.features.keypoints, keypoints);
  for (const Match& m : matches) {
    matched[static_cast<std::size_t>(m.query)] = reference->points[static_cast<std::size_t>(rows[m.train])];
  }
  return matches.size();
}

std::size_t Tracker::optimize(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched) const {
  std::vector<PoseObservation> observations;
  std::vector<std::size_t> keypoints;
  for (std::size_t i = 0; i < matched.size(); ++i) {
    const MapPoint* p = matched[i] == kNoId ? nullptr : map.point(matched[i]);
    if (!p) {
      matched[i] = kNoId;
      continue;
    }
    Measurement m;
    m.uv = frame.features.undistorted[i];
    m.right_u = frame.depth.has(i) ? frame.depth.right_u[i] : -1.0;
    m.sigma = scales_[static_cast<std::size_t>(frame.features.keypoints[i].octave)];
    observations.push_back({p->position, m});
    keypoints.push_back(i);
  }
  if (observations.size() < 3) {
    std::fill(matched.begin(), matched.end(), kNoId);
    return 0;
  }
  const PoseResult result = optimize_pose(T_cw, observations, model_);
  T_cw = result.T_cw;
  for (std::size_t o = 0; o < observations.size(); ++o) {
    if (!result.inlier[o]) matched[keypoints[o]] = kNoId;
  }
  return result.inliers;
}

std::vector<Id> Tracker::local_points(const Map& map, const std::vector<Id>& matched) const {
  std::map<Id, int> votes;
  for (Id id : matched) {
    const MapPoint* p = id == kNoId ? nullptr : map.point(id);
    if (!p) continue;
    for (const auto& observation : p->observations) ++votes[observation.first];
  }
  std::set<Id> keyframes;
  for (const auto& [keyframe, count] : votes) {
    keyframes.insert(keyframe);
    for (Id other : map.best_covisible(keyframe, static_cast<std::size_t>(options_.local_keyframes)))
      keyframes.insert(other);
  }
  std::set<Id> points;
  for (Id keyframe : keyframes) {
    const KeyFrame* k = map.keyframe(keyframe);
    if (!k) continue;
    for (Id id : k->points) {
      if (id != kNoId) points.insert(id);
    }
  }
  return {points.begin(), points.end()};
}

bool Tracker::need_keyframe(const TrackingFrame& frame, const Map& map, const std::vector<Id>& matched) const {
  if (frame.mapping_queue >= static_cast<std::size_t>(options_.keyframe_max_queued)) return false;
  if (frame.index - last_keyframe_frame_ >= static_cast<std::size_t>(options_.keyframe_max_frames)) return true;
  const double close = close_depth_;
  std::size_t tracked = 0, close_tracked = 0, close_untracked = 0;
  for (std::size_t i = 0; i < matched.size(); ++i) {
    const bool is_close = frame.depth.has(i) && frame.depth.depth[i] < close;
    if (matched[i] != kNoId) {
      ++tracked;
      close_tracked += is_close;
    } else {
      close_untracked += is_close;
    }
  }
  // The reference keyframe's established points: seen by several keyframes (ORB-SLAM's rule:
  // 3 observations, 2 while the map has at most two keyframes).
  const KeyFrame* reference = map.keyframe(reference_);
  const std::size_t min_observations = map.keyframes().size() <= 2 ? 2 : 3;
  std::size_t reference_points = 0;
  if (reference) {
    for (Id id : reference->points) {
      const MapPoint* p = id == kNoId ? nullptr : map.point(id);
      reference_points += p && p->observations.size() >= min_observations ? 1 : 0;
    }
  }
  const bool few_tracked = tracked < options_.keyframe_tracked_ratio * reference_points;
  const bool need_close = close_tracked < static_cast<std::size_t>(options_.keyframe_close_tracked) &&
                          close_untracked > static_cast<std::size_t>(options_.keyframe_close_untracked);
  return (few_tracked || need_close) && tracked > kMinTrackedForKeyframe;
}

Id Tracker::make_keyframe(TrackingFrame& frame, Map& map, const SE3& T_cw, const std::vector<Id>& matched,
                          std::size_t min_new_points) {
  KeyFrame keyframe;
  keyframe.frame_index = frame.index;
  keyframe.stamp = frame.stamp;
  keyframe.T_cw = T_cw;
  keyframe.features = frame.features;
  keyframe.features.pyramid.clear();  // only stereo matching needs the level images: ~1 MB per keyframe saved
  keyframe.depth = frame.depth;
  keyframe.points.assign(frame.features.size(), kNoId);
  keyframe.parent = reference_;
  const Id id = map.add_keyframe(std::move(keyframe));
  KeyFrame* k = map.keyframe(id);
  for (std::size_t i = 0; i < matched.size(); ++i) {
    if (matched[i] != kNoId && map.point(matched[i])) map.add_observation(matched[i], id, static_cast<int>(i));
  }
  // New points for features with depth and no map point: every close one, and at least the
  // keyframe_new_points_min nearest.
  std::vector<std::size_t> candidates;
  for (std::size_t i = 0; i < k->points.size(); ++i) {
    if (k->points[i] == kNoId && k->depth.has(i)) candidates.push_back(i);
  }
  std::sort(candidates.begin(), candidates.end(), [&](std::size_t a, std::size_t b) {
    return k->depth.depth[a] < k->depth.depth[b] || (k->depth.depth[a] == k->depth.depth[b] && a < b);
  });
  const double close = close_depth_;
  const SE3 T_wc = T_cw.inverse();
  std::size_t created = 0;
  for (std::size_t i : candidates) {
    const double z = k->depth.depth[i];
    if (z >= close && created >= min_new_points) break;
    MapPoint point;
    point.position = T_wc * camera_.unproject_undistorted(k->features.undistorted[i], z);
    point.first_keyframe = id;
    const Id point_id = map.add_point(std::move(point));
    map.add_observation(point_id, id, static_cast<int>(i));
    map.update_point_statistics(point_id, scales_);
    ++created;
  }
  for (Id point_id : map.keyframe(id)->points) {
    if (point_id != kNoId) map.update_point_statistics(point_id, scales_);
  }
  map.update_connections(id);
  reference_ = id;
  last_keyframe_frame_ = frame.index;
  return id;
}

bool Tracker::initialize(TrackingFrame& frame, Map& map, TrackResult& result) {
  if (frame.depth.matched() < static_cast<std::size_t>(options_.init_min_points)) return false;
  const SE3 T_cw = SE3::Identity();
  const std::vector<Id> none(frame.features.size(), kNoId);
  // The first keyframe of a map gets a point for every feature with depth.
  result.new_keyframe = make_keyframe(frame, map, T_cw, none, frame.features.size());
  last_T_cw_ = T_cw;
  velocity_.reset();
  last_matched_.clear();
  for (Id id : map.keyframe(result.new_keyframe)->points) {
    if (id != kNoId) last_matched_.push_back(id);
  }
  result.T_cw = T_cw;
  result.reference = reference_;
  result.matches = result.inliers = last_matched_.size();
  return true;
}

// Under the map's shared lock: the motion model (then a wider window), else the reference
// keyframe, then the local map. Returns the inliers of the last optimisation; T_cw and matched
// hold the estimate, `local` the local map's points, result.matches the local-map matches.
std::size_t Tracker::estimate_pose(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                                   std::vector<Id>& local, TrackResult& result) const {
  const auto enough = [&](std::size_t count) { return count >= static_cast<std::size_t>(options_.min_motion_matches); };
  std::size_t inliers = 0;
  if (velocity_ && state_ == TrackingState::Ok) {
    std::size_t found = match_by_projection(frame, last_matched_, map, T_cw, options_.motion_radius_px, matched);
    if (!enough(found)) {
      std::fill(matched.begin(), matched.end(), kNoId);
      found = match_by_projection(frame, last_matched_, map, T_cw, kWiderRadius * options_.motion_radius_px, matched);
    }
    if (enough(found)) inliers = optimize(frame, map, T_cw, matched);
  }
  if (!enough(inliers)) {
    std::fill(matched.begin(), matched.end(), kNoId);
    T_cw = last_T_cw_;
    inliers = enough(match_reference(frame, map, matched)) ? optimize(frame, map, T_cw, matched) : 0;
  }
  if (!enough(inliers)) return inliers;
  local = local_points(map, matched);
  match_by_projection(frame, local, map, T_cw, options_.local_map_radius_px, matched);
  result.matches =
      static_cast<std::size_t>(std::count_if(matched.begin(), matched.end(), [](Id id) { return id != kNoId; }));
  return optimize(frame, map, T_cw, matched);
}

// Under the map's exclusive lock: the point statistics culling relies on, and a keyframe when the
// policy asks for one.
void Tracker::update_map(TrackingFrame& frame, Map& map, const SE3& T_cw, const std::vector<Id>& matched,
                         const std::vector<Id>& local, TrackResult& result) {
  for (Id id : local) {
    if (MapPoint* p = map.point(id)) ++p->visible;
  }
  for (Id id : matched) {
    if (MapPoint* p = id == kNoId ? nullptr : map.point(id)) ++p->found;
  }
  if (need_keyframe(frame, map, matched)) {
    result.new_keyframe =
        make_keyframe(frame, map, T_cw, matched, static_cast<std::size_t>(options_.keyframe_new_points_min));
  }
}

TrackResult Tracker::track(TrackingFrame frame, Atlas& atlas) {
  TrackResult result;
  if (state_ == TrackingState::Lost) {
    atlas.start_new_map();
    state_ = TrackingState::NotInitialized;
    reference_ = kNoId;
    result.new_map = true;
  }
  Map& map = atlas.active();
  if (state_ == TrackingState::NotInitialized) {
    std::unique_lock lock(map.mutex());
    if (initialize(frame, map, result)) {
      state_ = TrackingState::Ok;
      lost_frames_ = 0;
    }
    result.state = state_;
    return result;
  }
  std::vector<Id> matched(frame.features.size(), kNoId);
  SE3 T_cw = velocity_ ? *velocity_ * last_T_cw_ : last_T_cw_;
  std::vector<Id> local;
  {
    std::shared_lock lock(map.mutex());
    result.inliers = estimate_pose(frame, map, T_cw, matched, local, result);
  }
  if (result.inliers < static_cast<std::size_t>(options_.min_inliers)) {
    state_ = ++lost_frames_ > options_.lost_after_frames ? TrackingState::Lost : TrackingState::RecentlyLost;
    result.state = state_;
    return result;
  }
  {
    std::unique_lock lock(map.mutex());
    update_map(frame, map, T_cw, matched, local, result);
  }
  state_ = TrackingState::Ok;
  lost_frames_ = 0;
  velocity_ = T_cw * last_T_cw_.inverse();
  last_T_cw_ = T_cw;
  last_matched_.clear();
  for (Id id : matched) {
    if (id != kNoId) last_matched_.push_back(id);
  }
  result.state = state_;
  result.T_cw = T_cw;
  result.reference = reference_;
  return result;
}

}  // namespace sp
