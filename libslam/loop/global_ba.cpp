#include "loop/global_ba.h"

#include <mutex>
#include <shared_mutex>

#include "core/stopwatch.h"
#include "loop/loop_closer.h"
#include "mapping/ba_problem.h"

namespace sp {

namespace {

bool raised(const std::atomic<bool>* flag) { return flag && flag->load(); }

// Under the exclusive lock: the solved poses and points, and what the solve did not see carried along.
std::size_t apply(const BaProblem& problem, const BaResult& result, Map& map) {
  std::map<Id, SE3> before;
  for (const auto& [id, k] : map.keyframes()) before.emplace(id, k.T_cw);
  std::map<Id, std::size_t> solved;
  for (std::size_t i = 0; i < problem.local_ids.size(); ++i) solved.emplace(problem.local_ids[i], i);
  std::size_t propagated = 0;
  for (const auto& [id, old_pose] : before) {
    KeyFrame* k = map.keyframe(id);
    if (const auto it = solved.find(id); it != solved.end()) {
      if (!problem.poses[it->second].fixed) k->T_cw = result.poses[it->second];
      continue;
    }
    const KeyFrame* parent = map.keyframe(k->parent);
    if (!parent || !before.count(k->parent)) continue;
    k->T_cw = old_pose * before.at(k->parent).inverse() * parent->T_cw;
    ++propagated;
  }
  std::map<Id, Id> unseen;
  const std::map<Id, Id> references = point_references(map);
  std::size_t n = 0;
  for (const auto& [point_id, keyframe_id] : references) {
    while (n < problem.point_ids.size() && problem.point_ids[n] < point_id) ++n;
    if (n < problem.point_ids.size() && problem.point_ids[n] == point_id) continue;
    unseen.emplace(point_id, keyframe_id);
  }
  move_points_with_keyframes(map, before, unseen);
  for (std::size_t i = 0; i < problem.point_ids.size(); ++i) {
    if (MapPoint* p = map.point(problem.point_ids[i])) p->position = result.points[i];
  }
  map.note_correction();
  return propagated;
}

}  // namespace

GlobalBundleAdjuster::GlobalBundleAdjuster(const LoopOptions& options, const ProjectionModel& model,
                                           std::vector<double> scales)
    : options_(options), model_(model), scales_(std::move(scales)) {}

GlobalBaReport GlobalBundleAdjuster::run(Map& map, const std::atomic<bool>* abort) const {
  GlobalBaReport report;
  BaProblem problem;
  {
    std::shared_lock lock(map.mutex());
    if (map.keyframes().size() < 2) return report;
    std::vector<Id> every;
    for (const auto& [id, k] : map.keyframes()) every.push_back(id);
    problem = collect_ba_problem(map, std::move(every), scales_);
  }
  report.keyframes = problem.local_ids.size();
  report.points = problem.point_ids.size();
  report.observations = problem.observations.size();
  if (problem.observations.empty() || raised(abort)) return report;
  const Stopwatch solve;
  BaOptions ba;
  ba.first_iterations = options_.global_ba_iterations;
  ba.second_iterations = options_.global_ba_iterations;
  const BaResult result = bundle_adjust(problem.poses, problem.points, problem.observations, model_, ba, abort);
  report.solve_ms = solve.milliseconds();
  report.solver = result.stats;
  if (raised(abort)) return report;
  const Stopwatch applying;
  std::unique_lock lock(map.mutex());
  report.propagated = apply(problem, result, map);
  report.applied = true;
  report.apply_ms = applying.milliseconds();
  return report;
}

}  // namespace sp
