#include "map/map.h"

#include <algorithm>

#include "core/error.h"

namespace sp {

Id Map::add_keyframe(KeyFrame keyframe) {
  keyframe.id = next_keyframe_++;
  if (keyframe.points.size() != keyframe.features.size()) keyframe.points.assign(keyframe.features.size(), kNoId);
  const Id id = keyframe.id;
  if (!keyframe.bow.empty()) places_.add(id, keyframe.bow);
  awaiting_ += keyframe.awaiting_mask ? 1 : 0;
  keyframes_.put(id, std::move(keyframe));
  return id;
}

void Map::restore_keyframe(KeyFrame keyframe) {
  const Id id = keyframe.id;
  keyframe.awaiting_mask = false;  // a loaded map's keyframes await nothing
  if (!keyframe.bow.empty()) places_.add(id, keyframe.bow);
  next_keyframe_ = std::max(next_keyframe_, id + 1);
  keyframes_.put(id, std::move(keyframe));
}

void Map::restore_point(MapPoint point) {
  const Id id = point.id;
  next_point_ = std::max(next_point_, id + 1);
  points_.put(id, std::move(point));
}

void Map::set_next_ids(Id next_keyframe, Id next_point) {
  next_keyframe_ = std::max(next_keyframe_, next_keyframe);
  next_point_ = std::max(next_point_, next_point);
}

Id Map::add_point(MapPoint point) {
  point.id = next_point_++;
  const Id id = point.id;
  points_.put(id, std::move(point));
  return id;
}

KeyFrame* Map::keyframe(Id id) { return keyframes_.find(id); }
MapPoint* Map::point(Id id) { return points_.find(id); }
const KeyFrame* Map::keyframe(Id id) const { return keyframes_.find(id); }
// Each point once by a flag per point id (ids are dense), then only the distinct ones sorted: the
// local map of 20 keyframes names ~2,000 points ~10 times each, and sorting every mention was
// a tenth of tracking's local-map search.
std::vector<Id> Map::points_seen_by(const std::set<Id>& keyframe_ids) const {
  std::vector<bool> listed(static_cast<std::size_t>(next_point_), false);
  std::vector<Id> seen;
  for (Id id : keyframe_ids) {
    const KeyFrame* k = keyframe(id);
    if (!k) continue;
    for (Id point : k->points) {
      // (an id outside 0..next_point_ names no point: skipped like an erased one)
      if (point < 0 || point >= next_point_ || listed[static_cast<std::size_t>(point)]) continue;
      listed[static_cast<std::size_t>(point)] = true;
      seen.push_back(point);
    }
  }
  std::sort(seen.begin(), seen.end());
  return seen;
}

std::vector<PlaceCandidate> Map::place_candidates(const BowVector& bow, const PlaceQueryOptions& options,
                                                  const KeyframeDatabase::Excluded& excluded) const {
  return places_.query(
      bow, [this](KeyframeId k, std::size_t count) { return best_covisible(k, count); }, options, excluded);
}

const MapPoint* Map::point(Id id) const { return points_.find(id); }

bool Map::add_observation(Id point_id, Id keyframe_id, int keypoint) {
  MapPoint* p = point(point_id);
  KeyFrame* k = keyframe(keyframe_id);
  if (!p || !k) throw Error("add_observation: unknown point or keyframe");
  if (k->is_dynamic(static_cast<std::size_t>(keypoint))) return false;
  k->points.at(static_cast<std::size_t>(keypoint)) = point_id;
  p->observations[keyframe_id] = keypoint;
  return true;
}

std::size_t Map::mark_dynamic(Id keyframe_id, const cv::Mat& mask, std::size_t considered) {
  KeyFrame* k = keyframe(keyframe_id);
  if (!k || mask.empty()) return 0;
  if (k->awaiting_mask) --awaiting_;
  k->awaiting_mask = false;
  k->dynamic.resize(k->features.keypoints.size(), 0);
  std::size_t erased = 0;
  for (std::size_t i = 0; i < std::min(considered, k->features.keypoints.size()); ++i) {
    const cv::Point p(cvRound(k->features.keypoints[i].pt.x), cvRound(k->features.keypoints[i].pt.y));
    if (p.x < 0 || p.y < 0 || p.x >= mask.cols || p.y >= mask.rows || mask.at<unsigned char>(p) == 0) continue;
    k->dynamic[i] = 1;
    if (k->points[i] != kNoId && point(k->points[i])) {
      erase_point(k->points[i]);
      ++erased;
    }
  }
  return erased;
}

std::size_t Map::mark_keypoints_dynamic(Id keyframe_id, const std::vector<int>& keypoints) {
  KeyFrame* k = keyframe(keyframe_id);
  if (!k) return 0;
  k->dynamic.resize(k->features.keypoints.size(), 0);
  std::size_t erased = 0;
  for (int i : keypoints) {
    if (i < 0 || static_cast<std::size_t>(i) >= k->dynamic.size()) continue;
    k->dynamic[static_cast<std::size_t>(i)] = 1;
    const Id p = k->points[static_cast<std::size_t>(i)];
    if (p != kNoId && point(p)) {
      erase_point(p);
      ++erased;
    }
  }
  return erased;
}

std::size_t Map::release_awaiting(std::size_t frame) {
  std::size_t released = 0;
  for (auto& [id, k] : keyframes_) {
    if (k.awaiting_mask && k.frame_index < frame) {
      k.awaiting_mask = false;
      ++released;
    }
  }
  awaiting_ -= released;
  return released;
}

bool Map::usable_for_tracking(Id point_id) const {
  const MapPoint* p = point(point_id);
  if (!p) return false;
  if (awaiting_ == 0) return true;
  const KeyFrame* first = keyframe(p->first_keyframe);
  return !first || !first->awaiting_mask;
}

int Map::observation_weight(const MapPoint& p) const {
  int weight = 0;
  for (const auto& [keyframe_id, keypoint] : p.observations) {
    const KeyFrame* k = keyframe(keyframe_id);
    const auto i = static_cast<std::size_t>(keypoint);
    weight += k && i < k->depth.depth.size() && k->depth.has(i) ? kDepthObservationWeight : 1;
  }
  return weight;
}

void Map::erase_point(Id point_id) {
  MapPoint* p = point(point_id);
  if (!p) return;
  for (const auto& [keyframe_id, keypoint] : p->observations) {
    if (KeyFrame* k = keyframe(keyframe_id)) k->points[static_cast<std::size_t>(keypoint)] = kNoId;
  }
  points_.erase(point_id);
}

void Map::replace_point(Id from, Id into) {
  if (from == into) return;
  MapPoint* a = point(from);
  MapPoint* b = point(into);
  if (!a || !b) return;
  for (const auto& [keyframe_id, keypoint] : a->observations) {
    KeyFrame* k = keyframe(keyframe_id);
    if (!k) continue;
    if (b->observations.count(keyframe_id)) {
      k->points[static_cast<std::size_t>(keypoint)] = kNoId;  // already seen through another keypoint
    } else {
      k->points[static_cast<std::size_t>(keypoint)] = into;
      b->observations[keyframe_id] = keypoint;
    }
  }
  b->visible += a->visible;
  b->found += a->found;
  points_.erase(from);
}

void Map::update_connections(Id keyframe_id) {
  KeyFrame* k = keyframe(keyframe_id);
  if (!k) return;
  std::map<Id, int> shared;
  for (Id point_id : k->points) {
    const MapPoint* p = point_id == kNoId ? nullptr : point(point_id);
    if (!p) continue;
    for (const auto& entry : p->observations) {
      if (entry.first != keyframe_id) ++shared[entry.first];
    }
  }
  // Drop old edges, then add the ones over the threshold (or the strongest one, so every
  // keyframe stays connected).
  for (const auto& [other, weight] : k->covisible) {
    if (KeyFrame* o = keyframe(other)) o->covisible.erase(keyframe_id);
  }
  k->covisible.clear();
  Id best = kNoId;
  int best_weight = 0;
  for (const auto& [other, weight] : shared) {
    if (weight > best_weight) {
      best = other;
      best_weight = weight;
    }
    if (weight >= kCovisibilityEdge) {
      k->covisible[other] = weight;
      keyframe(other)->covisible[keyframe_id] = weight;
    }
  }
  if (k->covisible.empty() && best != kNoId) {
    k->covisible[best] = best_weight;
    keyframe(best)->covisible[keyframe_id] = best_weight;
  }
  if (k->parent == kNoId && best != kNoId && best < keyframe_id) k->parent = best;
}

bool Map::neighbours_linked_without(Id keyframe_id, int min_shared) const {
  const KeyFrame* k = keyframe(keyframe_id);
  if (!k || k->covisible.size() < 2) return true;
  // neighbour -> its slot, by id (keyframe ids are dense: a table is cheaper than a search per
  // observation, the inner loop below, over many laps' observers)
  constexpr std::size_t kNoSlot = static_cast<std::size_t>(-1);
  const Id largest = std::max(keyframes_.entries().rbegin()->first, k->covisible.rbegin()->first);
  std::vector<std::size_t> slot_of(static_cast<std::size_t>(largest) + 1, kNoSlot);
  std::vector<Id> neighbours;
  for (const auto& [other, weight] : k->covisible) {
    slot_of[static_cast<std::size_t>(other)] = neighbours.size();
    neighbours.push_back(other);
  }
  const std::size_t count = neighbours.size();
  // Points shared by each pair of neighbours, the erased keyframe's observations aside: row `slot`
  // holds, for every later slot, the points of neighbour `slot` that it sees too. Rows are counted
  // when the search needs them, and the search ends once every neighbour is reached, so a well
  // linked window (the usual case) counts one or two rows instead of all of them.
  std::vector<std::vector<int>> shared(count);
  const auto row = [&](std::size_t slot) -> const std::vector<int>& {
    std::vector<int>& counts = shared[slot];
    if (!counts.empty()) return counts;
    counts.assign(count, 0);
    const KeyFrame* o = keyframe(neighbours[slot]);
    if (!o) return counts;
    for (Id point_id : o->points) {
      const MapPoint* p = point_id == kNoId ? nullptr : point(point_id);
      if (!p) continue;
      for (const auto& entry : p->observations) {
        const auto observer = static_cast<std::size_t>(entry.first);
        const std::size_t other = observer < slot_of.size() ? slot_of[observer] : kNoSlot;
        if (other != kNoSlot && other > slot) ++counts[other];
      }
    }
    return counts;
  };
  std::vector<bool> reached(count, false);
  std::vector<std::size_t> frontier = {0};
  reached[0] = true;
  std::size_t unreached = count - 1;
  while (!frontier.empty() && unreached > 0) {
    const std::size_t a = frontier.back();
    frontier.pop_back();
    for (std::size_t b = 0; b < count; ++b) {
      if (reached[b]) continue;
      const int weight = a < b ? row(a)[b] : row(b)[a];
      if (weight >= min_shared) {
        reached[b] = true;
        frontier.push_back(b);
        --unreached;
      }
    }
  }
  return unreached == 0;
}

void Map::erase_keyframe(Id keyframe_id) {
  KeyFrame* k = keyframe(keyframe_id);
  if (!k) return;
  if (k->awaiting_mask) --awaiting_;
  places_.erase(keyframe_id);
  for (std::size_t i = 0; i < k->points.size(); ++i) {
    MapPoint* p = k->points[i] == kNoId ? nullptr : point(k->points[i]);
    if (!p) continue;
    p->observations.erase(keyframe_id);
  }
  for (const auto& [other, weight] : k->covisible) {
    if (KeyFrame* o = keyframe(other)) o->covisible.erase(keyframe_id);
  }
  for (Id other : k->loop_edges) {
    if (KeyFrame* o = keyframe(other)) o->loop_edges.erase(keyframe_id);
  }
  const Id parent = k->parent;
  for (auto& [id, other] : keyframes_) {
    if (other.parent == keyframe_id) other.parent = parent;
  }
  keyframes_.erase(keyframe_id);
}

void Map::update_point_statistics(Id point_id, const std::vector<double>& scales) {
  MapPoint* p = point(point_id);
  if (!p || p->observations.empty()) return;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  std::vector<const unsigned char*> descriptors;
  std::vector<std::pair<Id, int>> views;
  for (const auto& [keyframe_id, keypoint] : p->observations) {
    const KeyFrame* k = keyframe(keyframe_id);
    if (!k) continue;
    normal += (p->position - k->centre()).normalized();
    descriptors.push_back(k->features.descriptors.ptr(keypoint));
    views.emplace_back(keyframe_id, keypoint);
  }
  if (normal.norm() > 0) p->normal = normal.normalized();
  const KeyFrame* reference = keyframe(p->observations.begin()->first);
  if (reference) {
    const int level = reference->features.keypoints[static_cast<std::size_t>(p->observations.begin()->second)].octave;
    const double distance = (p->position - reference->centre()).norm();
    p->reference_level = level;
    p->reference_distance = distance;
    p->max_distance = distance * scales[static_cast<std::size_t>(level)];
    p->min_distance = p->max_distance / scales.back();
  }
  // The descriptor depends on the views alone (keyframe descriptors never change): after a move
  // (bundle adjustment) with the same views it is still the one computed for them.
  if (descriptors.empty() || (views == p->descriptor_views && !p->descriptor.empty())) return;
  p->descriptor = central_descriptor(descriptors);
  p->descriptor_views = std::move(views);
}

cv::Mat Map::central_descriptor(const std::vector<const unsigned char*>& descriptors) {
  // The descriptor with the least median distance to the others.
  std::size_t best = 0;
  int best_median = INT32_MAX;
  std::vector<int> distances;
  for (std::size_t i = 0; i < descriptors.size(); ++i) {
    distances.clear();
    for (std::size_t j = 0; j < descriptors.size(); ++j) {
      if (i != j) distances.push_back(descriptor_distance(descriptors[i], descriptors[j]));
    }
    if (distances.empty()) break;
    std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
    if (distances[distances.size() / 2] < best_median) {
      best_median = distances[distances.size() / 2];
      best = i;
    }
  }
  return cv::Mat(1, OrbExtractor::kDescriptorBytes, CV_8UC1, const_cast<unsigned char*>(descriptors[best])).clone();
}

std::vector<Id> Map::best_covisible(Id id, std::size_t count) const {
  const KeyFrame* k = keyframe(id);
  if (!k) return {};
  std::vector<std::pair<int, Id>> edges;
  for (const auto& [other, weight] : k->covisible) edges.emplace_back(-weight, other);
  std::sort(edges.begin(), edges.end());
  std::vector<Id> out;
  for (std::size_t i = 0; i < edges.size() && i < count; ++i) out.push_back(edges[i].second);
  return out;
}

}  // namespace sp

namespace sp {

Id remapped(const std::map<Id, Id>& remap, Id id) {
  const auto it = remap.find(id);
  return it == remap.end() ? kNoId : it->second;
}

namespace {

void move_point(MapPoint& p, const SE3& T_new_old) {
  p.position = T_new_old * p.position;
  p.normal = (T_new_old.linear() * p.normal).normalized();
}

}  // namespace

MapRemap Map::absorb(Map& other, const SE3& T_this_other) {
  MapRemap remap;
  for (const auto& [id, k] : other.keyframes_) remap.keyframes.emplace(id, next_keyframe_++);
  for (const auto& [id, p] : other.points_) remap.points.emplace(id, next_point_++);
  const SE3 T_other_this = T_this_other.inverse();
  for (auto& [old_id, k] : other.keyframes_) {
    KeyFrame moved = std::move(k);
    moved.id = remap.keyframes.at(old_id);
    moved.T_cw = moved.T_cw * T_other_this;
    for (Id& point : moved.points) point = remapped(remap.points, point);
    std::map<Id, int> covisible;
    for (const auto& [neighbour, weight] : moved.covisible) {
      if (const Id n = remapped(remap.keyframes, neighbour); n != kNoId) covisible.emplace(n, weight);
    }
    moved.covisible = std::move(covisible);
    moved.parent = remapped(remap.keyframes, moved.parent);
    std::set<Id> loop_edges;
    for (Id edge : moved.loop_edges) {
      if (const Id n = remapped(remap.keyframes, edge); n != kNoId) loop_edges.insert(n);
    }
    moved.loop_edges = std::move(loop_edges);
    if (!moved.bow.empty()) places_.add(moved.id, moved.bow);
    awaiting_ += moved.awaiting_mask ? 1 : 0;
    const Id id = moved.id;
    keyframes_.put(id, std::move(moved));
  }
  for (auto& [old_id, p] : other.points_) {
    MapPoint moved = std::move(p);
    moved.id = remap.points.at(old_id);
    move_point(moved, T_this_other);
    std::map<Id, int> observations;
    for (const auto& [keyframe_id, keypoint] : moved.observations) {
      if (const Id n = remapped(remap.keyframes, keyframe_id); n != kNoId) observations.emplace(n, keypoint);
    }
    moved.observations = std::move(observations);
    std::vector<std::pair<Id, int>> views;
    for (const auto& [keyframe_id, keypoint] : moved.descriptor_views) {
      if (const Id n = remapped(remap.keyframes, keyframe_id); n != kNoId) views.emplace_back(n, keypoint);
    }
    moved.descriptor_views = std::move(views);
    moved.first_keyframe = remapped(remap.keyframes, moved.first_keyframe);
    const Id id = moved.id;
    points_.put(id, std::move(moved));
  }
  other.keyframes_.clear();
  other.points_.clear();
  other.places_ = KeyframeDatabase{};
  other.awaiting_ = 0;
  other.note_correction();
  return remap;
}

void Map::transform(const SE3& T_new_old) {
  const SE3 T_old_new = T_new_old.inverse();
  for (auto& [id, k] : keyframes_) k.T_cw = k.T_cw * T_old_new;
  for (auto& [id, p] : points_) move_point(p, T_new_old);
}

Id Map::tree_root(Id keyframe_id) const {
  const KeyFrame* k = keyframe(keyframe_id);
  if (!k) return kNoId;
  std::set<Id> visited{keyframe_id};
  while (k->parent != kNoId && visited.insert(k->parent).second) {
    const KeyFrame* parent = keyframe(k->parent);
    if (!parent) break;
    k = parent;
  }
  return k->id;
}

void Map::graft_tree(Id keyframe_id, Id parent_id) {
  if (!keyframe(keyframe_id) || !keyframe(parent_id) || tree_root(keyframe_id) == tree_root(parent_id)) return;
  Id previous = parent_id;
  Id current = keyframe_id;
  while (current != kNoId) {
    KeyFrame* k = keyframe(current);
    if (!k) break;
    const Id next = k->parent;
    k->parent = previous;
    previous = current;
    current = next;
  }
}

bool Atlas::set_active(std::size_t index) {
  std::lock_guard lock(mutex_);
  if (index >= maps_.size() || states_[index] != MapState::Live) return false;
  active_ = index;
  return true;
}

std::size_t Atlas::live_maps() const {
  std::lock_guard lock(mutex_);
  return static_cast<std::size_t>(std::count(states_.begin(), states_.end(), MapState::Live));
}

void Atlas::replace_maps(std::deque<Map>&& maps, std::size_t active) {
  std::lock_guard lock(mutex_);
  maps_.swap(maps);
  states_.assign(maps_.size(), MapState::Live);
  merges_.clear();
  active_ = active;
}

Map& Atlas::start_new_map() {
  std::lock_guard lock(mutex_);
  active_ = maps_.size();
  add_map();
  return maps_.back();
}

bool Atlas::begin_merge(std::size_t from, std::size_t into) {
  std::lock_guard lock(mutex_);
  if (from == into || from >= maps_.size() || into >= maps_.size() || from == active_) return false;
  if (states_[from] != MapState::Live || states_[into] != MapState::Live) return false;
  states_[from] = MapState::Merging;
  return true;
}

void Atlas::finish_merge(MapMerge merge) {
  std::lock_guard lock(mutex_);
  states_.at(merge.from) = MapState::Merged;
  merges_.push_back(std::move(merge));
}

void Atlas::cancel_merge(std::size_t from) {
  std::lock_guard lock(mutex_);
  if (from < states_.size() && states_[from] == MapState::Merging) states_[from] = MapState::Live;
}

std::optional<std::size_t> Atlas::merged_into(std::size_t map) const {
  std::lock_guard lock(mutex_);
  for (const MapMerge& merge : merges_) {
    if (merge.from == map) return merge.into;
  }
  return std::nullopt;
}

std::pair<std::size_t, Id> Atlas::resolve(std::size_t map, Id id) const {
  std::lock_guard lock(mutex_);
  for (const MapMerge& merge : merges_) {  // in order: a map merged later into a third follows on
    if (merge.from != map) continue;
    map = merge.into;
    id = remapped(merge.keyframes, id);
  }
  return {map, id};
}

}  // namespace sp
