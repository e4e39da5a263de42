#include "loop/loop_detector.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "place/bow_matcher.h"

namespace sp {

namespace {

constexpr std::size_t kConfirmingNeighbours = 3;  // covisible neighbours asked to confirm, best first

// A keyframe seen as a frame (for the pose search shared with tracking).
TrackingFrame frame_view(const KeyFrame& k) {
  TrackingFrame frame;
  frame.index = k.frame_index;
  frame.stamp = k.stamp;
  frame.features = k.features;
  frame.depth = k.depth;
  return frame;
}

bool has_point(const Map& map, const KeyFrame& k, std::size_t i) {
  return k.points[i] != kNoId && map.point(k.points[i]) != nullptr;
}

// The weakest BoW score between `k` and its covisible neighbours (0 without any).
double weakest_neighbour_score(const KeyFrame& k, const Map& map) {
  double weakest = 0.0;
  bool any = false;
  for (const auto& [other, weight] : k.covisible) {
    const KeyFrame* n = map.keyframe(other);
    if (!n || n->bow.empty()) continue;
    const double score = score_l1(k.bow, n->bow);
    weakest = any ? std::min(weakest, score) : score;
    any = true;
  }
  return weakest;
}

}  // namespace

LoopDetector::LoopDetector(const LoopOptions& options, const PlaceOptions& place, const PoseSearch& search)
    : options_(options), place_(place), search_(search) {}

void LoopDetector::closed_at(Id keyframe) {
  pending_.reset();
  quiet_until_ = keyframe + options_.keyframes_after_loop;
}

std::vector<Id> LoopDetector::window_of(const Map& map, Id candidate) const {
  const std::vector<Id> covisible = map.best_covisible(candidate, static_cast<std::size_t>(options_.window_keyframes));
  std::set<Id> keyframes(covisible.begin(), covisible.end());
  keyframes.insert(candidate);
  return map.points_seen_by(keyframes);
}

std::size_t LoopDetector::guided_search(const KeyFrame& k, const Map& target, const std::vector<Id>& window, SE3& T_kw,
                                        std::vector<Id>& matched) const {
  const TrackingFrame frame = frame_view(k);
  if (matched.size() != k.features.size()) matched.assign(k.features.size(), kNoId);
  std::size_t inliers = 0;
  for (int round = 0; round < 2; ++round) {
    search_.match_by_projection(frame, window, target, T_kw, options_.search_radius_px, matched);
    inliers = search_.optimize(frame, target, T_kw, matched);
    if (inliers == 0) break;
  }
  return inliers;
}

std::optional<LoopMatch> LoopDetector::verify(const KeyFrame& k, const Sides& sides, const KeyFrame& candidate,
                                              double score) const {
  const Map& own = sides.own;
  const Map& target = sides.target;
  std::vector<bool> usable(k.points.size(), false);
  for (std::size_t i = 0; i < k.points.size(); ++i) usable[i] = has_point(own, k, i);
  std::vector<Match> matches =
      match_by_words(k.features.descriptors, k.words, k.features.keypoints, usable, candidate.features.descriptors,
                     candidate.words, candidate.features.keypoints);
  matches.erase(
      std::remove_if(matches.begin(), matches.end(),
                     [&](const Match& m) { return !has_point(target, candidate, static_cast<std::size_t>(m.train)); }),
      matches.end());
  LoopMatch out;
  out.keyframe = k.id;
  out.candidate = candidate.id;
  out.candidate_frame = candidate.frame_index;
  out.score = score;
  out.word_matches = matches.size();
  if (matches.size() < static_cast<std::size_t>(options_.min_word_matches)) return std::nullopt;
  const std::vector<double>& scales = search_.scales();
  std::vector<PointPair> pairs;
  for (const Match& m : matches) {
    const auto i = static_cast<std::size_t>(m.query), j = static_cast<std::size_t>(m.train);
    PointPair p;
    p.a = k.T_cw * own.point(k.points[i])->position;
    p.b = candidate.T_cw * target.point(candidate.points[j])->position;
    p.uv_a = k.features.undistorted[i];
    p.uv_b = candidate.features.undistorted[j];
    p.sigma_a = scales[static_cast<std::size_t>(k.features.keypoints[i].octave)];
    p.sigma_b = scales[static_cast<std::size_t>(candidate.features.keypoints[j].octave)];
    pairs.push_back(p);
  }
  SimilarityRansacOptions ransac;
  ransac.iterations = options_.ransac_iterations;
  ransac.min_inliers = static_cast<std::size_t>(options_.min_ransac_inliers);
  ransac.seed = static_cast<unsigned>(k.id * 7919 + candidate.id);
  const PinholeOptions& intrinsics = search_.camera().intrinsics();
  const ProjectionModel model{intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy, 0.0};
  const SimilarityEstimate estimate = estimate_similarity(pairs, model, ransac);
  if (!estimate.found) return std::nullopt;
  out.ransac_inliers = estimate.inliers;
  out.matched.assign(k.features.size(), kNoId);
  for (std::size_t n = 0; n < matches.size(); ++n) {
    if (estimate.inlier[n])
      out.matched[static_cast<std::size_t>(matches[n].query)] =
          candidate.points[static_cast<std::size_t>(matches[n].train)];
  }
  SE3 T_kw = estimate.S_ab.rigid() * candidate.T_cw;
  out.inliers = guided_search(k, target, window_of(target, candidate.id), T_kw, out.matched);
  if (out.inliers < static_cast<std::size_t>(options_.min_inliers)) return std::nullopt;
  out.T_kc = T_kw * candidate.T_cw.inverse();
  return out;
}

bool LoopDetector::plausible(const KeyFrame& k, const Map& map, const LoopMatch& match) const {
  const KeyFrame* candidate = map.keyframe(match.candidate);
  if (!candidate) return false;
  // The camera's path from the candidate to k: their keyframes in frame order (ids follow it too,
  // except for keyframes a merge brought in under new ids).
  std::vector<std::pair<std::size_t, Eigen::Vector3d>> path_keyframes;
  for (const auto& [id, other] : map.keyframes()) {
    if (other.frame_index >= candidate->frame_index && other.frame_index <= k.frame_index)
      path_keyframes.emplace_back(other.frame_index, other.centre());
  }
  std::sort(path_keyframes.begin(), path_keyframes.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  double path = 0.0;
  for (std::size_t i = 1; i < path_keyframes.size(); ++i)
    path += (path_keyframes[i].second - path_keyframes[i - 1].second).norm();
  const Eigen::Vector3d corrected_centre = (match.T_kc * candidate->T_cw).inverse().translation();
  return (corrected_centre - k.centre()).norm() <= options_.drift_floor_m + options_.max_drift_ratio * path;
}

bool LoopDetector::agrees(const SE3& implied, const SE3& refined) const {
  const double moved = (refined.inverse().translation() - implied.inverse().translation()).norm();
  const double turned = Eigen::AngleAxisd(refined.linear() * implied.linear().transpose()).angle() * 180.0 / M_PI;
  return moved <= options_.merge_confirm_max_m && turned <= options_.merge_confirm_max_deg;
}

std::size_t LoopDetector::confirm_with_neighbours(const KeyFrame& k, const Sides& sides, const LoopMatch& match) const {
  const KeyFrame* candidate = sides.target.keyframe(match.candidate);
  if (!candidate) return 0;
  const SE3 T_kw_corrected = match.T_kc * candidate->T_cw;
  const std::vector<Id> window = window_of(sides.target, match.candidate);
  std::size_t confirmed = 0;
  for (Id id : sides.own.best_covisible(k.id, kConfirmingNeighbours)) {
    const KeyFrame* n = sides.own.keyframe(id);
    if (!n) continue;
    const SE3 implied = n->T_cw * k.T_cw.inverse() * T_kw_corrected;
    SE3 T_nw = implied;
    std::vector<Id> matched;
    const std::size_t inliers = guided_search(*n, sides.target, window, T_nw, matched);
    if (inliers >= static_cast<std::size_t>(options_.confirm_min_inliers) && (!sides.merge || agrees(implied, T_nw)))
      ++confirmed;
  }
  return confirmed;
}

std::optional<LoopMatch> LoopDetector::carry_forward(const KeyFrame& k, const Sides& sides,
                                                     const LoopMatch& pending) const {
  const KeyFrame* earlier = sides.own.keyframe(pending.keyframe);
  const KeyFrame* candidate = sides.target.keyframe(pending.candidate);
  if (!earlier || !candidate) return std::nullopt;
  // The drift between the earlier keyframe and this one is small: carry its correction over.
  const SE3 implied = k.T_cw * earlier->T_cw.inverse() * pending.T_kc * candidate->T_cw;
  SE3 T_kw = implied;
  LoopMatch out = pending;
  out.keyframe = k.id;
  out.inliers = guided_search(k, sides.target, window_of(sides.target, pending.candidate), T_kw, out.matched);
  if (out.inliers < static_cast<std::size_t>(options_.confirm_min_inliers)) return std::nullopt;
  if (sides.merge && !agrees(implied, T_kw)) return std::nullopt;
  out.T_kc = T_kw * candidate->T_cw.inverse();
  return out;
}

std::optional<LoopMatch> LoopDetector::advance(std::optional<Pending>& pending, const KeyFrame& k, const Sides& sides,
                                               std::size_t accept_inliers, LoopDetection& detection) const {
  if (auto carried = carry_forward(k, sides, pending->match)) {
    carried->confirmations = pending->match.confirmations + 1;
    pending->match = *carried;
  }
  ++pending->tried;
  std::optional<LoopMatch> out;
  const bool confirmed = pending->match.confirmations >= static_cast<std::size_t>(options_.confirmations);
  const bool carried_here = pending->match.keyframe == k.id;
  if (confirmed && (!carried_here || pending->match.inliers >= accept_inliers)) {
    if (carried_here) out = pending->match;
    pending.reset();
  } else if (pending->tried >= options_.pending_keyframes) {
    pending.reset();
  }
  detection.pending = pending.has_value();
  return out;
}

std::optional<LoopMatch> LoopDetector::try_candidates(const KeyFrame& k, const Sides& sides,
                                                      const std::vector<PlaceCandidate>& candidates, bool check_drift,
                                                      std::optional<Pending>& pending, LoopDetection& detection) const {
  std::size_t tried = 0;
  for (const PlaceCandidate& c : candidates) {
    if (tried++ == static_cast<std::size_t>(options_.max_candidates)) break;
    const KeyFrame* candidate = sides.target.keyframe(c.keyframe);
    if (!candidate) continue;
    std::optional<LoopMatch> match = verify(k, sides, *candidate, c.score);
    if (!match) continue;
    ++detection.verified;
    if (check_drift && !plausible(k, sides.own, *match)) {
      ++detection.implausible;
      continue;
    }
    match->confirmations = confirm_with_neighbours(k, sides, *match);
    if (match->confirmations >= static_cast<std::size_t>(options_.confirmations)) return match;
    if (options_.pending_keyframes > 0) {
      pending = Pending{std::move(*match), 0};
      detection.pending = true;
      return std::nullopt;
    }
  }
  return std::nullopt;
}

LoopDetection LoopDetector::detect(Id keyframe, const Map& map) {
  LoopDetection detection;
  const KeyFrame* k = map.keyframe(keyframe);
  if (!k || k->bow.empty()) return detection;
  const Sides sides{map, map};
  if (pending_) {
    detection.loop = advance(pending_, *k, sides, 0, detection);
    if (detection.loop || detection.pending) return detection;
  }
  if (keyframe <= quiet_until_ || map.keyframes().size() < static_cast<std::size_t>(options_.min_keyframes))
    return detection;
  PlaceQueryOptions query = place_.query();
  query.min_score = weakest_neighbour_score(*k, map);
  const Id newest_candidate = keyframe - options_.min_keyframes;
  const auto excluded = [&](KeyframeId id) {
    return id == keyframe || id > newest_candidate || k->covisible.count(id) > 0;
  };
  const std::vector<PlaceCandidate> candidates = map.place_candidates(k->bow, query, excluded);
  detection.candidates = candidates.size();
  detection.loop = try_candidates(*k, sides, candidates, true, pending_, detection);
  return detection;
}

LoopDetection LoopDetector::detect_merge(Id keyframe, const Map& map, const std::vector<OtherMap>& others) {
  LoopDetection detection;
  const KeyFrame* k = map.keyframe(keyframe);
  if (!k || k->bow.empty()) return detection;
  if (pending_merge_) {
    const std::size_t target = pending_merge_->match.candidate_map;
    const auto other = std::find_if(others.begin(), others.end(), [&](const OtherMap& o) { return o.index == target; });
    if (other == others.end()) {
      pending_merge_.reset();
    } else {
      // A merge moves a whole map by this one keyframe's pose: it is taken on a keyframe that
      // matched as well as a candidate must at verification (loop.min_inliers), not merely enough
      // to confirm (a weld from a weak match leaves the two maps apart at the seam).
      detection.loop = advance(pending_merge_, *k, Sides{map, *other->map, true},
                               static_cast<std::size_t>(options_.min_inliers), detection);
      if (detection.loop || detection.pending) return detection;
    }
  }
  if (map.keyframes().size() < static_cast<std::size_t>(options_.merge_min_keyframes)) return detection;
  PlaceQueryOptions query = place_.query();
  query.min_score = weakest_neighbour_score(*k, map);
  for (const OtherMap& other : others) {
    const std::vector<PlaceCandidate> candidates = other.map->place_candidates(k->bow, query);
    detection.candidates += candidates.size();
    detection.loop = try_candidates(*k, Sides{map, *other.map, true}, candidates, false, pending_merge_, detection);
    if (pending_merge_) pending_merge_->match.candidate_map = other.index;
    if (detection.loop) detection.loop->candidate_map = other.index;
    if (detection.loop || detection.pending) return detection;
  }
  return detection;
}

}  // namespace sp
