#include "mapping/local_mapper.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <set>
#include <shared_mutex>

#include "core/error.h"
#include "core/stopwatch.h"
#include "feature/matcher.h"
#include "map/projection.h"
#include "mapping/ba_problem.h"
#include "optim/pose_optimizer.h"
#include "optim/triangulation.h"

namespace sp {

namespace {
constexpr Id kSurvivedAfter = 3;           // a recent point that lived this many keyframes is no longer recent
constexpr Id kJudgeAfter = 2;              // ... and is judged by its observations after this many
constexpr double kScaleConsistency = 1.5;  // distance ratio vs level-scale ratio tolerance (x scale factor)
constexpr double kFuseRadiusPx = 3.0;      // fusion search radius at level 0 (x the level scale)
}  // namespace

LocalMapper::LocalMapper(const MappingOptions& options, const ProjectionModel& model, const PinholeCamera& camera,
                         std::vector<double> scales)
    : options_(options), model_(model), camera_(camera), scales_(std::move(scales)) {
  if (scales_.empty()) throw Error("local mapping needs the pyramid scales");
}

namespace {
using SharedLock = TimedLock<std::shared_lock<std::shared_mutex>>;
using ExclusiveLock = TimedLock<std::unique_lock<std::shared_mutex>>;
}  // namespace

MappingStats LocalMapper::process(Id keyframe, Map& map, const std::atomic<bool>* stop) {
  MappingStats stats;
  const double cpu_start = thread_cpu_ms();
  std::vector<Id> neighbours;
  Stopwatch step;
  {
    const ExclusiveLock lock(map.mutex(), stats.exclusive);
    const KeyFrame* k = map.keyframe(keyframe);
    if (!k) return stats;
    for (Id id : k->points) {
      const MapPoint* p = id == kNoId ? nullptr : map.point(id);
      if (p && p->first_keyframe == keyframe) recent_points_.push_back(id);
    }
    stats.culled_points = cull_points(keyframe, map);
    neighbours = map.best_covisible(keyframe, static_cast<std::size_t>(options_.triangulation_neighbours));
  }
  stats.cull_points_ms = step.lap_milliseconds();
  for (Id neighbour : neighbours) stats.new_points += triangulate_with(keyframe, neighbour, map, stats);
  stats.triangulate_ms = step.lap_milliseconds();
  stats.fused = fuse(keyframe, neighbours, map, stats);
  stats.fuse_ms = step.lap_milliseconds();
  {
    const ExclusiveLock lock(map.mutex(), stats.exclusive);
    if (map.keyframe(keyframe)) map.update_connections(keyframe);
  }
  stats.connections_ms = step.lap_milliseconds();
  stats.ba_outliers = local_ba(keyframe, map, stop, stats);
  stats.ba_ms = step.lap_milliseconds();
  stats.culled_keyframes = cull_keyframes(keyframe, map, stats);
  stats.cull_keyframes_ms = step.lap_milliseconds();
  stats.cpu_ms = thread_cpu_ms() - cpu_start;
  return stats;
}

bool LocalMapper::established(const Map& map, const MapPoint& point) const {
  if (options_.min_observation_weight > 0) return map.observation_weight(point) >= options_.min_observation_weight;
  return static_cast<int>(point.observations.size()) >= options_.min_observations;
}

std::size_t LocalMapper::cull_points(Id keyframe, Map& map) {
  std::size_t culled = 0;
  std::vector<Id> keep;
  for (Id id : recent_points_) {
    const MapPoint* p = map.point(id);
    if (!p) continue;
    const Id age = keyframe - p->first_keyframe;
    if (p->found_ratio() < options_.min_found_ratio || (age >= kJudgeAfter && !established(map, *p))) {
      map.erase_point(id);
      ++culled;
    } else if (age < kSurvivedAfter) {
      keep.push_back(id);
    }
  }
  recent_points_ = std::move(keep);
  return culled;
}

namespace {

// The keypoints of `k` without a map point that may gain one (not on a dynamic object).
std::vector<int> unmatched_rows(const KeyFrame& k) {
  std::vector<int> rows;
  for (std::size_t i = 0; i < k.points.size(); ++i) {
    if (k.points[i] == kNoId && !k.is_dynamic(i)) rows.push_back(static_cast<int>(i));
  }
  return rows;
}

}  // namespace

std::vector<LocalMapper::NewPoint> LocalMapper::find_new_points(const KeyFrame& current, const KeyFrame& other) const {
  const std::vector<int> rows_a = unmatched_rows(current), rows_b = unmatched_rows(other);
  if (rows_a.empty() || rows_b.empty()) return {};
  const cv::Mat a = descriptor_rows(current.features.descriptors, rows_a);
  const cv::Mat b = descriptor_rows(other.features.descriptors, rows_b);
  std::vector<NewPoint> found;
  std::set<int> taken_a, taken_b;  // a keypoint gains one new point: the first match that passes
  for (const Match& m : match_ratio(a, b, options_.triangulation_ratio, kStrictDistance)) {
    const int i = rows_a[static_cast<std::size_t>(m.query)], j = rows_b[static_cast<std::size_t>(m.train)];
    if (taken_a.count(i) || taken_b.count(j)) continue;
    const std::optional<Eigen::Vector3d> X = new_point_position(current, i, other, j);
    if (!X) continue;
    found.push_back({i, j, *X});
    taken_a.insert(i);
    taken_b.insert(j);
  }
  return found;
}

std::size_t LocalMapper::triangulate_with(Id keyframe, Id neighbour, Map& map, MappingStats& stats) {
  std::vector<NewPoint> found;
  std::uint64_t corrections = 0;
  {
    const SharedLock lock(map.mutex(), stats.shared);
    const KeyFrame* current = map.keyframe(keyframe);
    const KeyFrame* other = map.keyframe(neighbour);
    if (!current || !other) return 0;
    found = find_new_points(*current, *other);
    corrections = map.corrections();
  }
  if (found.empty()) return 0;
  const ExclusiveLock lock(map.mutex(), stats.exclusive);
  // A loop correction moved the map meanwhile: the positions belong to the old frame.
  if (map.corrections() != corrections) return 0;
  const KeyFrame* current = map.keyframe(keyframe);
  const KeyFrame* other = map.keyframe(neighbour);
  if (!current || !other) return 0;
  std::size_t created = 0;
  for (const NewPoint& candidate : found) {
    const auto i = static_cast<std::size_t>(candidate.row), j = static_cast<std::size_t>(candidate.neighbour_row);
    // Tracking or a late segmentation may have changed the keypoints since the search.
    if (current->points[i] != kNoId || other->points[j] != kNoId || current->is_dynamic(i) || other->is_dynamic(j))
      continue;
    MapPoint point;
    point.position = candidate.position;
    point.first_keyframe = keyframe;
    const Id id = map.add_point(std::move(point));
    map.add_observation(id, keyframe, candidate.row);
    map.add_observation(id, neighbour, candidate.neighbour_row);
    map.update_point_statistics(id, scales_);
    recent_points_.push_back(id);
    ++created;
  }
  return created;
}

Eigen::Vector2d LocalMapper::normalised(const KeyFrame& k, int i) const {
  const Eigen::Vector2d& uv = k.features.undistorted[static_cast<std::size_t>(i)];
  return {(uv.x() - model_.cx) / model_.fx, (uv.y() - model_.cy) / model_.fy};
}

double LocalMapper::level_scale(const KeyFrame& k, int i) const {
  return scales_[static_cast<std::size_t>(k.features.keypoints[static_cast<std::size_t>(i)].octave)];
}

bool LocalMapper::reprojects(const KeyFrame& k, int i, const Eigen::Vector3d& X) const {
  const Eigen::Vector3d p = k.T_cw * X;
  if (p.z() <= 0) return false;
  const double sigma = level_scale(k, i);
  const Eigen::Vector2d error = camera_.project_undistorted(p) - k.features.undistorted[static_cast<std::size_t>(i)];
  return error.squaredNorm() <= kChi2Mono95 * sigma * sigma;
}

std::optional<Eigen::Vector3d> LocalMapper::new_point_position(const KeyFrame& a, int i, const KeyFrame& b,
                                                               int j) const {
  std::optional<Eigen::Vector3d> X = sp::triangulate(a.T_cw, b.T_cw, normalised(a, i), normalised(b, j));
  if (!X) return std::nullopt;
  if (parallax_cosine(a.T_cw, b.T_cw, *X) > options_.max_parallax_cosine) return std::nullopt;
  if (!reprojects(a, i, *X) || !reprojects(b, j, *X)) return std::nullopt;
  // Scale consistency: the distances to the two centres agree with the two keypoints' levels.
  const double scale_factor = scale_step(scales_);
  const double level_ratio = level_scale(a, i) / level_scale(b, j);
  const double distance_ratio = (*X - b.centre()).norm() / (*X - a.centre()).norm();
  if (distance_ratio * kScaleConsistency * scale_factor < level_ratio ||
      distance_ratio > level_ratio * kScaleConsistency * scale_factor) {
    return std::nullopt;
  }
  return X;
}

std::size_t LocalMapper::fuse(Id keyframe, const std::vector<Id>& neighbours, Map& map, MappingStats& stats) {
  std::size_t fused = 0;
  for (Id neighbour : neighbours) {
    std::vector<Id> own;
    {
      const SharedLock lock(map.mutex(), stats.shared);
      const KeyFrame* k = map.keyframe(keyframe);
      if (!k) return fused;
      for (Id id : k->points) {
        if (id != kNoId) own.push_back(id);
      }
    }
    fused += fuse_into(neighbour, own, map, stats);
  }
  std::set<Id> theirs;
  {
    const SharedLock lock(map.mutex(), stats.shared);
    for (Id neighbour : neighbours) {
      if (const KeyFrame* n = map.keyframe(neighbour)) {
        for (Id id : n->points) {
          if (id != kNoId) theirs.insert(id);
        }
      }
    }
  }
  fused += fuse_into(keyframe, {theirs.begin(), theirs.end()}, map, stats);
  return fused;
}

std::size_t LocalMapper::fuse_into(Id target, const std::vector<Id>& points, Map& map, MappingStats& stats) {
  UnobservedMatches found;
  {
    const SharedLock lock(map.mutex(), stats.shared);
    found = match_unobserved_points(map, target, points, camera_, scales_, kFuseRadiusPx);
  }
  if (found.matches.empty()) return 0;
  const ExclusiveLock lock(map.mutex(), stats.exclusive);
  std::size_t fused = 0;
  for (const Match& m : found.matches) {
    const Id incoming = found.ids[static_cast<std::size_t>(m.query)];
    KeyFrame* target_kf = map.keyframe(target);
    MapPoint* p = map.point(incoming);
    if (!target_kf || !p || p->observations.count(target)) continue;
    const Id present = target_kf->points[static_cast<std::size_t>(m.train)];
    if (present == kNoId || !map.point(present)) {
      map.add_observation(incoming, target, m.train);
    } else if (present != incoming) {
      const bool keep_present = map.point(present)->observations.size() >= p->observations.size();
      map.replace_point(keep_present ? incoming : present, keep_present ? present : incoming);
    }
    ++fused;
  }
  return fused;
}

std::size_t LocalMapper::local_ba(Id keyframe, Map& map, const std::atomic<bool>* stop, MappingStats& stats) {
  BaProblem problem;
  std::uint64_t corrections = 0;
  {
    const SharedLock lock(map.mutex(), stats.shared);
    if (!map.keyframe(keyframe)) return 0;
    std::vector<Id> window{keyframe};
    for (Id other : map.best_covisible(keyframe, static_cast<std::size_t>(options_.ba_window - 1)))
      window.push_back(other);
    problem = collect_ba_problem(map, std::move(window), scales_, static_cast<std::size_t>(options_.ba_max_fixed));
    corrections = map.corrections();
  }
  if (problem.observations.empty()) return 0;
  const BaResult result = bundle_adjust(problem.poses, problem.points, problem.observations, model_, BaOptions{}, stop);
  stats.ba = {problem.local_ids.size(), problem.fixed_ids.size(), problem.point_ids.size(), problem.observations.size(),
              result.stats.iterations};
  const ExclusiveLock lock(map.mutex(), stats.exclusive);
  // A loop correction or global BA moved the map meanwhile: this result belongs to the old frame.
  if (map.corrections() != corrections) return 0;
  return apply_ba_result(problem, result, map, scales_);
}

std::size_t LocalMapper::cull_keyframes(Id keyframe, Map& map, MappingStats& stats) {
  std::vector<Id> candidates;
  Id first = kNoId;
  {
    const SharedLock lock(map.mutex(), stats.shared);
    if (map.keyframes().empty()) return 0;
    first = map.keyframes().begin()->first;
    candidates = map.best_covisible(keyframe, static_cast<std::size_t>(options_.ba_window));
  }
  std::size_t culled = 0;
  for (Id candidate : candidates) {
    if (candidate == first || candidate == keyframe) continue;
    {
      const SharedLock lock(map.mutex(), stats.shared);
      if (!is_redundant(candidate, map)) continue;
    }
    const ExclusiveLock lock(map.mutex(), stats.exclusive);
    culled += retire(candidate, first, map) ? 1 : 0;
  }
  return culled;
}

bool LocalMapper::is_redundant(Id candidate, const Map& map) const {
  const KeyFrame* k = map.keyframe(candidate);
  if (!k || !k->loop_edges.empty()) return false;  // a loop closure's anchor stays (essential graph)
  std::size_t total = 0, redundant = 0;
  for (std::size_t i = 0; i < k->points.size(); ++i) {
    const MapPoint* p = k->points[i] == kNoId ? nullptr : map.point(k->points[i]);
    if (!p) continue;
    ++total;
    const int level = k->features.keypoints[i].octave;
    int observers = 0;
    for (const auto& [other, keypoint] : p->observations) {
      if (other == candidate) continue;
      const KeyFrame* o = map.keyframe(other);
      if (o && o->features.keypoints[static_cast<std::size_t>(keypoint)].octave <= level + 1) ++observers;
      if (observers >= options_.redundant_observers) break;  // enough: the rest cannot change it
    }
    redundant += observers >= options_.redundant_observers ? 1 : 0;
  }
  if (total == 0 || redundant < options_.redundant_fraction * total) return false;
  return map.neighbours_linked_without(candidate, Map::kCovisibilityEdge);
}

bool LocalMapper::retire(Id candidate, Id first, Map& map) {
  const KeyFrame* k = map.keyframe(candidate);
  if (!k || !k->loop_edges.empty() || !map.keyframe(first)) return false;  // changed since it was judged
  // Frames tracked against the culled keyframe follow the keyframe that shares most of its points
  // (its geometry), not its spanning-tree parent: after a loop correction the two can differ by the
  // drift between them, and the frames belong with the points they were tracked on.
  const std::vector<Id> best = map.best_covisible(candidate, 1);
  Id anchor = best.empty() ? k->parent : best.front();
  if (!map.keyframe(anchor)) anchor = first;
  retired_[candidate] = {anchor, k->T_cw * map.keyframe(anchor)->T_cw.inverse()};
  map.erase_keyframe(candidate);
  return true;
}

}  // namespace sp
