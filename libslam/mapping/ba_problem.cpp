#include "mapping/ba_problem.h"

#include <algorithm>
#include <map>

namespace sp {

namespace {

// The keyframes outside `local` that see `points`, at most `max_fixed` of them (0: all): those that
// see the most of the points, ascending ids.
std::vector<Id> fixed_observers(const Map& map, const std::vector<Id>& local, const std::vector<Id>& points,
                                std::size_t max_fixed) {
  std::vector<Id> observers;
  for (Id p : points) {
    for (const auto& observation : map.point(p)->observations) {
      if (!std::binary_search(local.begin(), local.end(), observation.first)) observers.push_back(observation.first);
    }
  }
  std::sort(observers.begin(), observers.end());
  if (max_fixed == 0) {  // every observer: no need to count what each sees
    observers.erase(std::unique(observers.begin(), observers.end()), observers.end());
    return observers;
  }
  std::vector<std::pair<std::size_t, Id>> shared;  // (points seen, keyframe)
  for (auto it = observers.begin(); it != observers.end();) {
    const auto end = std::upper_bound(it, observers.end(), *it);
    shared.emplace_back(static_cast<std::size_t>(end - it), *it);
    it = end;
  }
  if (shared.size() > max_fixed) {
    std::stable_sort(shared.begin(), shared.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    shared.resize(max_fixed);
  }
  std::vector<Id> fixed;
  fixed.reserve(shared.size());
  for (const auto& entry : shared) fixed.push_back(entry.second);
  std::sort(fixed.begin(), fixed.end());
  return fixed;
}

}  // namespace

BaProblem collect_ba_problem(const Map& map, std::vector<Id> local, const std::vector<double>& scales,
                             std::size_t max_fixed) {
  BaProblem problem;
  problem.local_ids = std::move(local);
  std::sort(problem.local_ids.begin(), problem.local_ids.end());
  for (Id id : problem.local_ids) {
    for (Id p : map.keyframe(id)->points) {
      if (p != kNoId && map.point(p)) problem.point_ids.push_back(p);
    }
  }
  std::sort(problem.point_ids.begin(), problem.point_ids.end());
  problem.point_ids.erase(std::unique(problem.point_ids.begin(), problem.point_ids.end()), problem.point_ids.end());
  problem.fixed_ids = fixed_observers(map, problem.local_ids, problem.point_ids, max_fixed);
  const Id first = map.keyframes().begin()->first;
  std::map<Id, std::size_t> pose_index;
  for (Id id : problem.local_ids) {
    pose_index[id] = problem.poses.size();
    problem.poses.push_back({map.keyframe(id)->T_cw, id == first});
  }
  for (Id id : problem.fixed_ids) {
    pose_index[id] = problem.poses.size();
    problem.poses.push_back({map.keyframe(id)->T_cw, true});
  }
  if (problem.fixed_ids.empty() && !problem.poses.front().fixed) problem.poses.front().fixed = true;  // the gauge
  for (std::size_t n = 0; n < problem.point_ids.size(); ++n) {
    const MapPoint* p = map.point(problem.point_ids[n]);
    problem.points.push_back(p->position);
    for (const auto& [kf, keypoint] : p->observations) {
      const KeyFrame* k = map.keyframe(kf);
      const auto pose = pose_index.find(kf);
      if (!k || pose == pose_index.end()) continue;  // a fixed observer over the cap
      const auto i = static_cast<std::size_t>(keypoint);
      Measurement m;
      m.uv = k->features.undistorted[i];
      m.right_u = k->depth.has(i) ? k->depth.right_u[i] : -1.0;
      m.sigma = scales[static_cast<std::size_t>(k->features.keypoints[i].octave)];
      problem.observations.push_back({pose->second, n, m});
      problem.observation_keys.emplace_back(problem.point_ids[n], kf);
    }
  }
  return problem;
}

std::size_t apply_ba_result(const BaProblem& problem, const BaResult& result, Map& map,
                            const std::vector<double>& scales) {
  for (std::size_t i = 0; i < problem.local_ids.size(); ++i) {
    if (KeyFrame* k = map.keyframe(problem.local_ids[i]); k && !problem.poses[i].fixed) k->T_cw = result.poses[i];
  }
  std::size_t outliers = 0;
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    if (!result.outlier[o]) continue;
    const auto [point_id, kf] = problem.observation_keys[o];
    MapPoint* p = map.point(point_id);
    KeyFrame* k = map.keyframe(kf);
    if (!p || !k) continue;
    const auto it = p->observations.find(kf);
    if (it == p->observations.end()) continue;
    k->points[static_cast<std::size_t>(it->second)] = kNoId;
    p->observations.erase(it);
    ++outliers;
  }
  for (std::size_t n = 0; n < problem.point_ids.size(); ++n) {
    MapPoint* p = map.point(problem.point_ids[n]);
    if (!p) continue;
    if (p->observations.empty()) {
      map.erase_point(problem.point_ids[n]);
      continue;
    }
    p->position = result.points[n];
    map.update_point_statistics(problem.point_ids[n], scales);
  }
  return outliers;
}

}  // namespace sp
