#include "loop/loop_closer.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "feature/matcher.h"
#include "loop/pose_graph.h"
#include "map/projection.h"

namespace sp {

namespace {

constexpr double kFuseRadiusPx = 4.0;  // loop fusion search radius at level 0 (x the level scale)
constexpr double kRadToDeg = 180.0 / M_PI;

using Edge = std::pair<Id, Id>;  // (lower id, higher id)

Edge edge(Id a, Id b) { return a < b ? Edge{a, b} : Edge{b, a}; }

std::set<Edge> covisibility_links(const Map& map, const std::set<Id>& keyframes) {
  std::set<Edge> links;
  for (Id id : keyframes) {
    if (const KeyFrame* k = map.keyframe(id)) {
      for (const auto& [other, weight] : k->covisible) links.insert(edge(id, other));
    }
  }
  return links;
}

// The essential graph's edges with the relative poses they keep: spanning tree, strong
// covisibility and earlier loop edges from the poses before the correction (`original`), the new
// loop links from the corrected poses (`initial`).
std::vector<PoseGraphEdge> essential_edges(const Map& map, const std::map<Id, std::size_t>& node,
                                           const std::map<Id, SE3>& original, const std::vector<SE3>& initial,
                                           const std::set<Edge>& new_links, int strong) {
  std::set<Edge> kept;
  for (const auto& [id, k] : map.keyframes()) {
    if (k.parent != kNoId && node.count(k.parent)) kept.insert(edge(id, k.parent));
    for (const auto& [other, weight] : k.covisible) {
      if (weight >= strong && node.count(other)) kept.insert(edge(id, other));
    }
    for (Id other : k.loop_edges) {
      if (node.count(other)) kept.insert(edge(id, other));
    }
  }
  std::vector<PoseGraphEdge> edges;
  for (const Edge& e : kept) {
    if (new_links.count(e)) continue;
    edges.push_back({node.at(e.first), node.at(e.second), relative_pose(original.at(e.first), original.at(e.second))});
  }
  for (const Edge& e : new_links) {
    const std::size_t i = node.at(e.first), j = node.at(e.second);
    edges.push_back({i, j, relative_pose(initial[i], initial[j])});
  }
  return edges;
}

}  // namespace

std::map<Id, SE3> keyframe_poses(const Map& map) {
  std::map<Id, SE3> poses;
  for (const auto& [id, k] : map.keyframes()) poses.emplace(id, k.T_cw);
  return poses;
}

std::map<Id, Id> point_references(const Map& map, const std::map<Id, Id>& assigned) {
  std::map<Id, Id> reference;
  for (const auto& [id, p] : map.points()) {
    if (const auto it = assigned.find(id); it != assigned.end()) {
      reference.emplace(id, it->second);
    } else if (map.keyframe(p.first_keyframe)) {
      reference.emplace(id, p.first_keyframe);
    } else if (!p.observations.empty()) {
      reference.emplace(id, p.observations.begin()->first);
    }
  }
  return reference;
}

void move_points_with_keyframes(Map& map, const std::map<Id, SE3>& before, const std::map<Id, Id>& reference) {
  for (const auto& [point_id, keyframe_id] : reference) {
    MapPoint* p = map.point(point_id);
    const KeyFrame* k = map.keyframe(keyframe_id);
    const auto old = before.find(keyframe_id);
    if (!p || !k || old == before.end()) continue;
    const SE3 motion = k->T_cw.inverse() * old->second;  // world before -> world after
    p->position = motion * p->position;
    p->normal = (motion.linear() * p->normal).normalized();
  }
}

LoopCloser::LoopCloser(const LoopOptions& options, const PinholeCamera& camera, std::vector<double> scales)
    : options_(options), camera_(camera), scales_(std::move(scales)) {}

void LoopCloser::fuse_match(Id keyframe, std::size_t keypoint, Id loop_point, Map& map, LoopCorrection& out) const {
  KeyFrame* k = map.keyframe(keyframe);
  MapPoint* q = map.point(loop_point);
  if (!k || !q || keypoint >= k->points.size()) return;
  const Id present = k->points[keypoint];
  if (present == loop_point) return;
  if (present != kNoId && map.point(present)) {
    map.replace_point(present, loop_point);
    ++out.fused;
  } else if (!q->observations.count(keyframe) &&
             map.add_observation(loop_point, keyframe, static_cast<int>(keypoint))) {
    ++out.new_observations;
  }
}

std::size_t LoopCloser::fuse_into(Id keyframe, const std::vector<Id>& points, Map& map, LoopCorrection& out) const {
  const UnobservedMatches found = match_unobserved_points(map, keyframe, points, camera_, scales_, kFuseRadiusPx);
  for (const Match& m : found.matches) {
    fuse_match(keyframe, static_cast<std::size_t>(m.train), found.ids[static_cast<std::size_t>(m.query)], map, out);
  }
  return found.matches.size();
}

namespace {

// Step 1: the window (the keyframe and its covisible neighbours) moves by `correction`; each of
// its points with the first window keyframe that sees it. Returns that point -> keyframe table.
std::map<Id, Id> move_window(const std::set<Id>& window, const SE3& correction, const std::map<Id, SE3>& original,
                             Map& map) {
  std::map<Id, Id> corrected_by;
  for (Id id : window) {
    KeyFrame* w = map.keyframe(id);
    if (!w) continue;
    w->T_cw = w->T_cw * correction;
    for (Id p : w->points) {
      if (p != kNoId && map.point(p)) corrected_by.emplace(p, id);
    }
  }
  move_points_with_keyframes(map, original, corrected_by);
  return corrected_by;
}

}  // namespace

void LoopCloser::optimise_essential_graph(Map& map, const std::set<Id>& fixed_keyframes,
                                          const std::map<Id, SE3>& original,
                                          const std::set<std::pair<Id, Id>>& new_links,
                                          const std::map<Id, Id>& corrected_by, LoopCorrection& out) const {
  const std::map<Id, SE3> before = keyframe_poses(map);
  std::map<Id, std::size_t> node;
  std::vector<SE3> initial;
  std::vector<bool> fixed;
  for (const auto& [id, T_cw] : before) {
    node.emplace(id, initial.size());
    initial.push_back(T_cw);
    fixed.push_back(fixed_keyframes.count(id) > 0);
  }
  const std::vector<PoseGraphEdge> edges =
      essential_edges(map, node, original, initial, new_links, options_.strong_covisibility);
  PoseGraphOptions graph;
  graph.iterations = options_.essential_graph_iterations;
  const PoseGraphResult result = optimise_pose_graph(initial, fixed, edges, graph);
  out.graph_keyframes = initial.size();
  out.graph_edges = edges.size();
  for (const auto& [id, n] : node) map.keyframe(id)->T_cw = result.poses[n];
  move_points_with_keyframes(map, before, point_references(map, corrected_by));
}

LoopCorrection LoopCloser::correct(const LoopMatch& match, Map& map) const {
  LoopCorrection out;
  out.keyframe = match.keyframe;
  out.candidate = match.candidate;
  const KeyFrame* k = map.keyframe(match.keyframe);
  const KeyFrame* candidate = map.keyframe(match.candidate);
  if (!k || !candidate) return out;
  const std::map<Id, SE3> original = keyframe_poses(map);
  const SE3 T_kw_corrected = match.T_kc * candidate->T_cw;
  out.translation_m = (T_kw_corrected.inverse().translation() - k->centre()).norm();
  out.rotation_deg = Eigen::AngleAxisd(T_kw_corrected.rotation() * k->T_cw.rotation().transpose()).angle() * kRadToDeg;

  // 1. The current window moves with the correction (T_wk T_kw').
  std::set<Id> window{match.keyframe};
  for (const auto& [other, weight] : k->covisible) window.insert(other);
  const std::map<Id, Id> corrected_by = move_window(window, k->T_cw.inverse() * T_kw_corrected, original, map);
  out.window = window.size();
  const std::set<Edge> new_links = weld(match, window, map, out);

  // 4.-5. The essential graph, then every point with its keyframe.
  optimise_essential_graph(map, {match.candidate}, original, new_links, corrected_by, out);
  map.note_correction();
  return out;
}

std::set<std::pair<Id, Id>> LoopCloser::weld(const LoopMatch& match, const std::set<Id>& window, Map& map,
                                             LoopCorrection& out) const {
  const std::set<Edge> links_before = covisibility_links(map, window);
  // 2. Fusion with the candidate's window.
  const std::vector<Id> loop_side =
      map.best_covisible(match.candidate, static_cast<std::size_t>(options_.window_keyframes));
  std::set<Id> loop_keyframes(loop_side.begin(), loop_side.end());
  loop_keyframes.insert(match.candidate);
  const std::vector<Id> loop_points = map.points_seen_by(loop_keyframes);
  for (std::size_t i = 0; i < match.matched.size(); ++i) {
    if (match.matched[i] != kNoId) fuse_match(match.keyframe, i, match.matched[i], map, out);
  }
  for (Id id : window) fuse_into(id, loop_points, map, out);

  // 3. Connections; the links that appeared join the loop.
  for (Id id : window) map.update_connections(id);
  std::set<Edge> new_links;
  for (const Edge& e : covisibility_links(map, window)) {
    const bool across = window.count(e.first) != window.count(e.second);
    if (across && !links_before.count(e)) new_links.insert(e);
  }
  new_links.insert(edge(match.keyframe, match.candidate));
  out.loop_links = new_links.size();
  map.keyframe(match.keyframe)->loop_edges.insert(match.candidate);
  map.keyframe(match.candidate)->loop_edges.insert(match.keyframe);
  return new_links;
}

}  // namespace sp
