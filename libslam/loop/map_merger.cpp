#include "loop/map_merger.h"

#include <cmath>

#include "mapping/ba_problem.h"

namespace sp {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// The verified match with the candidate side's ids as they are in the merged map.
LoopMatch remapped_match(const LoopMatch& match, const MapRemap& remap) {
  LoopMatch out = match;
  out.candidate = remapped(remap.keyframes, match.candidate);
  for (Id& point : out.matched) point = remapped(remap.points, point);
  return out;
}

}  // namespace

MapMerger::MapMerger(const LoopOptions& options, const ProjectionModel& model, const PinholeCamera& camera,
                     std::vector<double> scales)
    : options_(options), model_(model), closer_(options, camera, scales), scales_(std::move(scales)) {}

std::set<Id> MapMerger::welding_window(const Map& map, Id keyframe, Id candidate) const {
  const auto window_size = static_cast<std::size_t>(options_.window_keyframes);
  std::set<Id> window{keyframe, candidate};
  for (Id id : map.best_covisible(keyframe, window_size)) window.insert(id);
  for (Id id : map.best_covisible(candidate, window_size)) window.insert(id);
  return window;
}

std::size_t MapMerger::welding_ba(Map& map, const std::set<Id>& window) const {
  const BaProblem problem = collect_ba_problem(map, {window.begin(), window.end()}, scales_);
  if (problem.observations.empty()) return 0;
  const BaResult result = bundle_adjust(problem.poses, problem.points, problem.observations, model_, BaOptions{});
  return apply_ba_result(problem, result, map, scales_);
}

MergeReport MapMerger::merge(const LoopMatch& match, Map& into, Map& from, bool keep_from_frame) const {
  MergeReport report;
  const KeyFrame* k = into.keyframe(match.keyframe);
  const KeyFrame* candidate = from.keyframe(match.candidate);
  if (!k || !candidate) return report;
  // 1. K's verified pose in B's frame relates the frames: x_B = T_from_into x_A.
  const SE3 T_kw_from = match.T_kc * candidate->T_cw;
  const SE3 T_from_into = T_kw_from.inverse() * k->T_cw;
  report.moved_into_other = keep_from_frame;
  report.weld.translation_m = T_from_into.translation().norm();
  report.weld.rotation_deg = Eigen::AngleAxisd(T_from_into.linear()).angle() * kRadToDeg;
  if (keep_from_frame) into.transform(T_from_into);
  // 2. B's keyframes and points into A.
  report.keyframes_moved = from.keyframes().size();
  report.points_moved = from.points().size();
  report.remap = into.absorb(from, keep_from_frame ? SE3::Identity() : SE3(T_from_into.inverse()));
  report.merged = true;
  const LoopMatch welded = remapped_match(match, report.remap);
  if (welded.candidate == kNoId) return report;
  // 3. Welding: K and its covisible window (already in place) fused with the candidate's.
  std::set<Id> k_window{welded.keyframe};
  for (const auto& [other, weight] : into.keyframe(welded.keyframe)->covisible) k_window.insert(other);
  report.weld.keyframe = welded.keyframe;
  report.weld.candidate = welded.candidate;
  report.weld.window = k_window.size();
  const std::set<std::pair<Id, Id>> new_links = closer_.weld(welded, k_window, into, report.weld);
  into.graft_tree(welded.candidate, welded.keyframe);
  // 4. Bundle adjustment of the seam.
  const std::set<Id> window = welding_window(into, welded.keyframe, welded.candidate);
  const std::map<Id, SE3> before_ba = keyframe_poses(into);
  report.welding_keyframes = window.size();
  report.ba_outliers = welding_ba(into, window);
  // 5. The rest of the merged map follows the seam.
  std::map<Id, Id> corrected_by;
  for (Id id : window) {
    for (Id point : into.keyframe(id)->points) {
      if (point != kNoId && into.point(point)) corrected_by.emplace(point, id);
    }
  }
  closer_.optimise_essential_graph(into, window, before_ba, new_links, corrected_by, report.weld);
  into.note_correction();
  return report;
}

}  // namespace sp
