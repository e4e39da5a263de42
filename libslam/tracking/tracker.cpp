#include "tracking/tracker.h"

#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <shared_mutex>

#include "core/error.h"
#include "core/stopwatch.h"
#include "feature/matcher.h"
#include "place/bow_matcher.h"

namespace sp {

namespace {

constexpr double kReferenceRatio = 0.7;  // descriptor ratio test against the reference keyframe
constexpr double kWiderRadius = 2.0;     // second motion-model try with a wider window
constexpr std::size_t kMinTrackedForKeyframe = 15;
constexpr std::size_t kReferenceObservations = 3;  // keyframes that establish a reference point (counting rule)

// `motion` repeated `factor` times (rotation angle and translation scaled alike: exact for a
// pure rotation or translation, first order for a screw; factor 1 returns it unchanged).
SE3 scaled_motion(const SE3& motion, double factor) {
  if (factor == 1.0) return motion;
  const Eigen::AngleAxisd rotation(motion.rotation());
  SE3 scaled = SE3::Identity();
  scaled.linear() = Eigen::AngleAxisd(rotation.angle() * factor, rotation.axis()).toRotationMatrix();
  scaled.translation() = motion.translation() * factor;
  return scaled;
}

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

Tracker::Tracker(const TrackingOptions& options, const PlaceOptions& place, const Vocabulary* vocabulary,
                 const ProjectionModel& model, const PinholeCamera& camera, double close_depth,
                 std::vector<double> scales)
    : options_(options),
      place_(place),
      vocabulary_(vocabulary),
      search_(model, camera, std::move(scales)),
      relocaliser_(place, search_, options.local_keyframes),
      close_depth_(close_depth) {
  if (search_.scales().empty()) throw Error("tracking needs the pyramid scales");
}

void Tracker::ensure_words(TrackingFrame& frame) const {
  if (frame.has_words || !vocabulary_) return;
  const int levels_up = std::max(0, vocabulary_->levels() - place_.direct_index_depth);
  frame.bow = vocabulary_->transform(frame.features.descriptors, levels_up, frame.words);
  frame.has_words = true;
}

std::size_t Tracker::match_reference(TrackingFrame& frame, const Map& map, std::vector<Id>& matched) const {
  const KeyFrame* reference = map.keyframe(reference_);
  if (!reference) return 0;
  std::vector<bool> usable(reference->points.size(), false);
  for (std::size_t i = 0; i < reference->points.size(); ++i) {
    usable[i] = reference->points[i] != kNoId && map.usable_for_tracking(reference->points[i]);
  }
  if (vocabulary_ && !reference->words.empty()) {
    ensure_words(frame);
    BowMatchOptions options;
    options.ratio = kReferenceRatio;
    const std::vector<Match> matches =
        match_by_words(reference->features.descriptors, reference->words, reference->features.keypoints, usable,
                       frame.features.descriptors, frame.words, frame.features.keypoints, options);
    for (const Match& m : matches) {
      matched[static_cast<std::size_t>(m.train)] = reference->points[static_cast<std::size_t>(m.query)];
    }
    return matches.size();
  }
  std::vector<int> rows;
  for (std::size_t i = 0; i < usable.size(); ++i) {
    if (usable[i]) rows.push_back(static_cast<int>(i));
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

std::set<Id> Tracker::local_keyframes(const Map& map, const std::vector<Id>& matched) const {
  // Matched points per keyframe, counted in a table by keyframe id (ids are dense): late in a long
  // run a matched point has dozens of observers, and sorting every observation cost more than
  // the counting.
  std::vector<int> votes(static_cast<std::size_t>(map.next_ids().first), 0);
  std::vector<Id> voted;
  for (Id id : matched) {
    const MapPoint* p = id == kNoId ? nullptr : map.point(id);
    if (!p) continue;
    for (const auto& observation : p->observations) {
      const Id k = observation.first;
      if (k < 0 || k >= static_cast<Id>(votes.size())) continue;
      if (votes[static_cast<std::size_t>(k)]++ == 0) voted.push_back(k);
    }
  }
  std::sort(voted.begin(), voted.end());
  std::vector<std::pair<Id, int>> voters;  // keyframe, matched points it sees; in id order
  voters.reserve(voted.size());
  for (Id k : voted) voters.emplace_back(k, votes[static_cast<std::size_t>(k)]);
  // Strongest first (most matched points; ties by id, so runs repeat): every keyframe that sees a
  // matched point comes before any neighbour, and the cap cuts the weakest.
  std::stable_sort(voters.begin(), voters.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  const std::size_t cap = options_.local_map_keyframes > 0 ? static_cast<std::size_t>(options_.local_map_keyframes)
                                                           : std::numeric_limits<std::size_t>::max();
  std::set<Id> keyframes;
  for (const auto& voter : voters) {
    if (keyframes.size() >= cap) return keyframes;
    keyframes.insert(voter.first);
  }
  for (const auto& voter : voters) {
    for (Id other : map.best_covisible(voter.first, static_cast<std::size_t>(options_.local_keyframes))) {
      if (keyframes.size() >= cap) return keyframes;
      keyframes.insert(other);
    }
  }
  return keyframes;
}

std::vector<Id> Tracker::local_points(const Map& map, const std::vector<Id>& matched, TrackTimes& times) const {
  const std::set<Id> keyframes = local_keyframes(map, matched);
  std::vector<Id> points = map.points_seen_by(keyframes);
  if (map.has_awaiting()) {
    points.erase(std::remove_if(points.begin(), points.end(), [&](Id id) { return !map.usable_for_tracking(id); }),
                 points.end());
  }
  times.local_keyframes = keyframes.size();
  times.local_points = points.size();
  return points;
}

bool Tracker::established(const Map& map, const MapPoint& point, bool young_map) const {
  if (young_map) return point.observations.size() >= 2;
  if (options_.keyframe_reference_weight > 0)
    return map.observation_weight(point) >= options_.keyframe_reference_weight;
  return point.observations.size() >= kReferenceObservations;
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
  // The reference keyframe's established points (options_.keyframe_reference_weight; every point
  // two keyframes saw while the map has at most two).
  const KeyFrame* reference = map.keyframe(reference_);
  const bool young_map = map.keyframes().size() <= 2;
  std::size_t reference_points = 0;
  if (reference) {
    for (Id id : reference->points) {
      const MapPoint* p = id == kNoId ? nullptr : map.point(id);
      if (!p) continue;
      reference_points += established(map, *p, young_map) ? 1 : 0;
    }
  }
  const bool few_tracked = tracked < options_.keyframe_tracked_ratio * reference_points;
  const bool need_close = close_tracked < static_cast<std::size_t>(options_.keyframe_close_tracked) &&
                          close_untracked > static_cast<std::size_t>(options_.keyframe_close_untracked);
  return (few_tracked || need_close || tracked_coverage(frame, matched) < options_.keyframe_min_coverage) &&
         tracked > kMinTrackedForKeyframe;
}

double Tracker::tracked_coverage(const TrackingFrame& frame, const std::vector<Id>& matched) const {
  if (options_.keyframe_min_coverage <= 0.0) return 1.0;
  constexpr int kCells = 4;  // per side
  std::array<bool, kCells * kCells> featured{}, tracked{};
  const double width = search_.camera().width(), height = search_.camera().height();
  for (std::size_t i = 0; i < matched.size(); ++i) {
    const cv::Point2f& pt = frame.features.keypoints[i].pt;
    const int cx = std::clamp(static_cast<int>(pt.x * kCells / width), 0, kCells - 1);
    const int cy = std::clamp(static_cast<int>(pt.y * kCells / height), 0, kCells - 1);
    featured[static_cast<std::size_t>(cy * kCells + cx)] = true;
    if (matched[i] != kNoId) tracked[static_cast<std::size_t>(cy * kCells + cx)] = true;
  }
  const auto cells = std::count(featured.begin(), featured.end(), true);
  return cells == 0
             ? 1.0
             : static_cast<double>(std::count(tracked.begin(), tracked.end(), true)) / static_cast<double>(cells);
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
  keyframe.awaiting_mask = frame.mask_pending;
  ensure_words(frame);
  keyframe.bow = frame.bow;
  keyframe.words = frame.words;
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
    point.position = T_wc * search_.camera().unproject_undistorted(k->features.undistorted[i], z);
    point.first_keyframe = id;
    const Id point_id = map.add_point(std::move(point));
    map.add_observation(point_id, id, static_cast<int>(i));
    map.update_point_statistics(point_id, search_.scales());
    ++created;
  }
  for (Id point_id : map.keyframe(id)->points) {
    if (point_id != kNoId) map.update_point_statistics(point_id, search_.scales());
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
  last_stamp_ = frame.stamp;
  remember_reference_pose(map);
  velocity_.reset();
  result.matched = map.keyframe(result.new_keyframe)->points;
  remember_matches(frame, result.matched);
  result.T_cw = T_cw;
  result.reference = reference_;
  result.matches = result.inliers = last_matched_.size();
  frames_in_map_ = 1;
  return true;
}

void Tracker::remember_matches(const TrackingFrame& frame, const std::vector<Id>& matched) {
  last_matched_.clear();
  last_angles_.clear();
  for (std::size_t i = 0; i < matched.size(); ++i) {
    if (matched[i] == kNoId) continue;
    last_matched_.push_back(matched[i]);
    last_angles_.push_back(frame.features.keypoints[i].angle);
  }
}

void Tracker::remember_reference_pose(const Map& map) {
  corrections_seen_ = map.corrections();
  const KeyFrame* reference = map.keyframe(reference_);
  last_T_cr_ = reference ? last_T_cw_ * reference->T_cw.inverse() : last_T_cw_;
}

void Tracker::follow_corrections(const Map& map) {
  if (map.corrections() == corrections_seen_) return;
  corrections_seen_ = map.corrections();
  if (const KeyFrame* reference = map.keyframe(reference_)) last_T_cw_ = last_T_cr_ * reference->T_cw;
}

SE3 Tracker::predicted_pose(Timestamp stamp) const {
  if (!velocity_) return last_T_cw_;
  if (options_.motion_model_by_stamps && velocity_seconds_ > 0.0) {
    return scaled_motion(*velocity_, (stamp.seconds() - last_stamp_.seconds()) / velocity_seconds_) * last_T_cw_;
  }
  SE3 T_cw = last_T_cw_;
  for (int step = 0; step <= lost_frames_; ++step)
    T_cw = *velocity_ * T_cw;  // one step per frame since the last good one
  return T_cw;
}

std::optional<PosePrior> Tracker::motion_prior(Timestamp stamp) const {
  if (!velocity_ || lost_frames_ > 0 || options_.motion_prior_rotation_deg <= 0.0 ||
      options_.motion_prior_translation_m <= 0.0) {
    return std::nullopt;
  }
  constexpr double kRadiansPerDegree = 3.14159265358979323846 / 180.0;
  return PosePrior{predicted_pose(stamp), options_.motion_prior_rotation_deg * kRadiansPerDegree,
                   options_.motion_prior_translation_m};
}

std::size_t Tracker::initial_pose(TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                                  TrackTimes& times, const PosePrior* prior, bool* prior_used) const {
  *prior_used = false;
  const auto enough = [&](std::size_t count) { return count >= static_cast<std::size_t>(options_.min_motion_matches); };
  const int min_inliers = options_.min_initial_inliers > 0 ? options_.min_initial_inliers : options_.min_motion_matches;
  const auto trusted = [&](std::size_t count) { return count >= static_cast<std::size_t>(min_inliers); };
  std::size_t inliers = 0;
  if (velocity_ && lost_frames_ <= options_.motion_model_after_loss) {
    const Stopwatch motion;
    const std::vector<float>* angles = options_.motion_rotation_check ? &last_angles_ : nullptr;
    std::size_t found =
        search_.match_by_projection(frame, last_matched_, map, T_cw, options_.motion_radius_px, matched, angles);
    if (!enough(found)) {
      std::fill(matched.begin(), matched.end(), kNoId);
      found = search_.match_by_projection(frame, last_matched_, map, T_cw, kWiderRadius * options_.motion_radius_px,
                                          matched, angles);
    }
    times.motion_ms += motion.milliseconds();
    if (enough(found)) inliers = optimise(frame, map, T_cw, matched, times, prior);
    *prior_used = prior != nullptr && trusted(inliers);
  }
  if (!trusted(inliers)) {
    std::fill(matched.begin(), matched.end(), kNoId);
    T_cw = last_T_cw_;
    const Stopwatch reference;
    const bool matched_enough = enough(match_reference(frame, map, matched));
    times.reference_ms += reference.milliseconds();
    inliers = matched_enough ? optimise(frame, map, T_cw, matched, times) : 0;
  }
  return trusted(inliers) ? inliers : 0;
}

std::size_t Tracker::optimise(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                              TrackTimes& times, const PosePrior* prior) const {
  const Stopwatch time;
  const std::size_t inliers = search_.optimize(frame, map, T_cw, matched, prior);
  times.optimise_ms += time.milliseconds();
  return inliers;
}

std::size_t Tracker::drop_contradicted(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                                       TrackResult& result) const {
  const std::vector<int>& region = frame.provisional;
  if (region.empty()) return result.inliers;  // nothing given back: the usual frame
  const auto given_back = [&](std::size_t i) { return i < region.size() && region[i] >= 0; };
  std::vector<Id> ordinary = matched;
  bool any = false;
  for (std::size_t i = 0; i < ordinary.size(); ++i) {
    if (given_back(i) && ordinary[i] != kNoId) {
      ordinary[i] = kNoId;
      any = true;
    }
  }
  if (!any) return result.inliers;
  SE3 T_ordinary = T_cw;
  if (optimise(frame, map, T_ordinary, ordinary, result.times) < static_cast<std::size_t>(options_.min_inliers)) {
    return result.inliers;
  }
  std::map<int, std::pair<std::size_t, std::size_t>> agreeing;  // region -> (agreeing, matches)
  for (std::size_t i = 0; i < matched.size(); ++i) {
    const MapPoint* p = given_back(i) && matched[i] != kNoId ? map.point(matched[i]) : nullptr;
    if (!p) continue;
    auto& [agree, total] = agreeing[region[i]];
    agree += search_.agrees(frame, i, p->position, T_ordinary) ? 1 : 0;
    ++total;
  }
  for (const auto& [r, counts] : agreeing) {
    const double share = static_cast<double>(counts.first) / static_cast<double>(counts.second);
    if (share < frame.provisional_min_agreeing) result.contradicted.push_back(r);
  }
  if (result.contradicted.empty()) return result.inliers;
  T_cw = T_ordinary;
  for (std::size_t i = 0; i < matched.size(); ++i) {
    if (given_back(i) && std::count(result.contradicted.begin(), result.contradicted.end(), region[i])) {
      matched[i] = kNoId;
    }
  }
  return optimise(frame, map, T_cw, matched, result.times);
}

// Under the map's shared lock: the local map's points projected with the estimate, matched, and
// the pose optimised again. `local` gets the local map's points, result.matches the matches.
std::size_t Tracker::refine_with_local_map(const TrackingFrame& frame, const Map& map, SE3& T_cw,
                                           std::vector<Id>& matched, std::vector<Id>& local, TrackResult& result,
                                           const PosePrior* prior) const {
  const Stopwatch search;
  local = local_points(map, matched, result.times);
  search_.match_by_projection(frame, local, map, T_cw, options_.local_map_radius_px, matched);
  result.times.local_map_ms += search.milliseconds();
  result.matches =
      static_cast<std::size_t>(std::count_if(matched.begin(), matched.end(), [](Id id) { return id != kNoId; }));
  return optimise(frame, map, T_cw, matched, result.times, prior);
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

Tracker::PoseAnchor Tracker::anchor_of(const Map& map) const {
  PoseAnchor anchor;
  anchor.corrections = map.corrections();
  anchor.reference = reference_;
  if (const KeyFrame* reference = map.keyframe(reference_)) anchor.T_rw = reference->T_cw;
  return anchor;
}

SE3 Tracker::follow_anchor(const PoseAnchor& anchor, const Map& map, const SE3& T_cw) {
  const KeyFrame* reference = map.keyframe(anchor.reference);
  if (map.corrections() == anchor.corrections || !reference) return T_cw;
  const SE3 shift = anchor.T_rw.inverse() * reference->T_cw;  // old world -> corrected world, seen from the reference
  last_T_cw_ = last_T_cw_ * shift;
  return T_cw * shift;
}

// The frame is tracked at T_cw in `map`: the map learns from it, the motion model moves on.
void Tracker::accept(TrackingFrame& frame, Map& map, SE3 T_cw, const std::vector<Id>& matched,
                     const std::vector<Id>& local, const PoseAnchor& anchor, TrackResult& result) {
  {
    using Exclusive = TimedLock<std::unique_lock<std::shared_mutex>>;
    using Shared = TimedLock<std::shared_lock<std::shared_mutex>>;
    std::optional<Exclusive> exclusive;
    std::optional<Shared> shared;
    if (localize_) {
      shared.emplace(map.mutex(), result.times.shared);
    } else {
      exclusive.emplace(map.mutex(), result.times.exclusive);
    }
    T_cw = follow_anchor(anchor, map, T_cw);
    if (!localize_) {
      const Stopwatch update;
      update_map(frame, map, T_cw, matched, local, result);
      result.times.update_ms += update.milliseconds();
    }
    velocity_ = T_cw * last_T_cw_.inverse();
    velocity_seconds_ = frame.stamp.seconds() - last_stamp_.seconds();
    last_T_cw_ = T_cw;
    last_stamp_ = frame.stamp;
    remember_reference_pose(map);
    result.T_cr = last_T_cr_;
  }
  state_ = TrackingState::Ok;
  lost_frames_ = 0;
  remember_matches(frame, matched);
  ++frames_in_map_;
  result.state = state_;
  result.T_cw = T_cw;
  result.reference = reference_;
  result.matched = matched;
  result.local_points = local;
}

// Relocalisation in each of `maps` in turn; the first success makes its map the active one and
// tracks the frame there (local map included).
bool Tracker::relocalise_into(TrackingFrame& frame, Atlas& atlas, const std::vector<std::size_t>& maps,
                              TrackResult& result) {
  if (!vocabulary_ || maps.empty()) return false;
  const Stopwatch time;
  ensure_words(frame);
  RelocalisationAttempt& attempt = result.relocalisation;
  attempt.attempted = true;
  for (std::size_t m : maps) {
    Map& map = atlas.map(m);
    SE3 T_cw;
    std::vector<Id> matched, local;
    std::size_t inliers = 0;
    Relocalisation found;
    PoseAnchor anchor;
    {
      const TimedLock<std::shared_lock<std::shared_mutex>> lock(map.mutex(), result.times.shared);
      found = relocaliser_.relocalise(frame, map);
      attempt.candidates += found.candidates;
      attempt.inliers = std::max(attempt.inliers, found.inliers);
      attempt.map = m;
      if (!found.success) continue;
      T_cw = found.T_cw;
      matched = found.matched;
      inliers = refine_with_local_map(frame, map, T_cw, matched, local, result, nullptr);
      anchor = anchor_of(map);
      anchor.reference = found.keyframe;
      if (const KeyFrame* k = map.keyframe(found.keyframe)) anchor.T_rw = k->T_cw;
    }
    if (inliers < static_cast<std::size_t>(place_.min_inliers)) continue;
    const std::size_t previous = atlas.active_index();
    if (m != previous) {
      if (!atlas.set_active(m)) continue;  // loop closing is merging that map into another
      links_.push_back({previous, m, frame.index});
      result.returned_from = previous;
      frames_in_map_ = 0;
    }
    attempt.success = true;
    attempt.inliers = inliers;
    result.inliers = inliers;
    reference_ = found.keyframe;
    last_keyframe_frame_ = frame.index;
    velocity_.reset();
    last_T_cw_ = T_cw;
    needs_new_map_ = false;
    accept(frame, map, T_cw, matched, local, anchor, result);
    result.map = m;
    attempt.milliseconds = time.milliseconds();
    return true;
  }
  attempt.milliseconds = time.milliseconds();
  return false;
}

void Tracker::start_in_loaded_maps(bool localize) {
  needs_new_map_ = true;
  localize_ = localize;
  state_ = TrackingState::NotInitialized;
}

void Tracker::track_without_map(TrackingFrame& frame, Atlas& atlas, TrackResult& result) {
  if (needs_new_map_) {
    // Lost for good: every map may know this place (the active one first); only a frame no map
    // knows starts a new one, and only once it can (no empty maps while the images are dark).
    const std::size_t active = atlas.active_index();
    std::vector<std::size_t> every;
    for (std::size_t m = atlas.size(); m-- > 0;) every.push_back(m);
    std::stable_partition(every.begin(), every.end(), [&](std::size_t m) { return m == active; });
    if (relocalise_into(frame, atlas, every, result)) return;
    if (localize_ || frame.depth.matched() < static_cast<std::size_t>(options_.init_min_points)) {
      result.state = state_;
      return;
    }
    atlas.start_new_map();
    needs_new_map_ = false;
    reference_ = kNoId;
    frames_in_map_ = 0;
    result.new_map = true;
    result.map = atlas.active_index();
  }
  Map& map = atlas.active();
  const TimedLock<std::unique_lock<std::shared_mutex>> lock(map.mutex(), result.times.exclusive);
  if (initialize(frame, map, result)) {
    state_ = TrackingState::Ok;
    lost_frames_ = 0;
  }
  result.state = state_;
}

TrackResult Tracker::track(TrackingFrame frame, Atlas& atlas) {
  TrackResult result;
  const std::size_t active = atlas.active_index();
  result.map = active;
  // Maps started before the active one, newest first: a map started after a loss looks for the
  // maps it lost (never the other way round, so tracking does not flip between two maps).
  std::vector<std::size_t> older;
  for (std::size_t m = active; m-- > 0;) older.push_back(m);
  if (state_ == TrackingState::Lost) {
    needs_new_map_ = true;
    state_ = TrackingState::NotInitialized;
  }
  if (state_ == TrackingState::NotInitialized) {
    track_without_map(frame, atlas, result);
    return result;
  }
  const bool try_older = try_other_maps_ && state_ == TrackingState::Ok && !older.empty() &&
                         frames_in_map_ % static_cast<std::size_t>(place_.other_maps_every) == 0;
  if (try_older && relocalise_into(frame, atlas, older, result)) return result;
  Map& map = atlas.active();
  std::vector<Id> matched(frame.features.size(), kNoId);
  SE3 T_cw;
  std::vector<Id> local;
  PoseAnchor anchor;
  {
    const TimedLock<std::shared_lock<std::shared_mutex>> lock(map.mutex(), result.times.shared);
    follow_corrections(map);
    T_cw = predicted_pose(frame.stamp);
    const std::optional<PosePrior> prior = motion_prior(frame.stamp);
    bool prior_used = false;
    if (initial_pose(frame, map, T_cw, matched, result.times, prior ? &*prior : nullptr, &prior_used) > 0) {
      result.inliers = refine_with_local_map(frame, map, T_cw, matched, local, result, prior_used ? &*prior : nullptr);
      if (result.inliers >= static_cast<std::size_t>(options_.min_inliers)) {
        result.inliers = drop_contradicted(frame, map, T_cw, matched, result);
      }
    }
    anchor = anchor_of(map);
  }
  if (result.inliers >= static_cast<std::size_t>(options_.min_inliers)) {
    accept(frame, map, T_cw, matched, local, anchor, result);
    return result;
  }
  // A failed frame relocalises in the active map first, then in the older ones (a jump into a
  // place an older map knows: tracking in the new map fails on the first frame there).
  std::vector<std::size_t> lost_in{active};
  lost_in.insert(lost_in.end(), older.begin(), older.end());
  if (relocalise_into(frame, atlas, lost_in, result)) return result;
  state_ = ++lost_frames_ > options_.lost_after_frames ? TrackingState::Lost : TrackingState::RecentlyLost;
  result.state = state_;
  return result;
}

}  // namespace sp
