#pragma once
// The map: keyframes and map points, owned here and nowhere else, referred to by integer ids.
//
// Ownership is settled in one place: the Map holds every KeyFrame and MapPoint by value in
// id-ordered containers (IdTable: a std::map plus a lookup table by id), and every
// cross-reference (a keyframe's map points, a point's observations, covisibility edges, the
// spanning tree) is an id. Iteration is therefore in id order and runs repeat exactly; a culled
// entity is erased once and its memory is freed.
// Thread use: the tracking thread reads while local mapping writes; both go through the Map's
// shared mutex, held only for the short copy-in / write-back steps (see system/), never while
// optimising.
#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <shared_mutex>
#include <vector>

#include "core/se3.h"
#include "core/timestamp.h"
#include "feature/measurements.h"
#include "feature/orb_extractor.h"
#include "map/id_table.h"
#include "place/keyframe_database.h"

namespace sp {

using Id = std::int64_t;
inline constexpr Id kNoId = -1;

struct MapPoint {
  Id id = kNoId;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // X_w [m]
  cv::Mat descriptor;                                  // 1 x 32 bytes, the most central of its views
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   // mean viewing direction (unit)
  double min_distance = 0.0, max_distance = 0.0;       // scale-invariance range [m]
  int reference_level = 0;                             // level in the keyframe that created it
  double reference_distance = 1.0;                     // its distance from that keyframe
  std::map<Id, int> observations;                      // keyframe id -> keypoint index
  std::vector<std::pair<Id, int>> descriptor_views;    // the views `descriptor` was chosen from
  Id first_keyframe = kNoId;
  int visible = 1;  // frames in whose view the point was
  int found = 1;    // frames in which it was matched
  double found_ratio() const { return static_cast<double>(found) / std::max(visible, 1); }
};

struct KeyFrame {
  Id id = kNoId;
  std::size_t frame_index = 0;
  Timestamp stamp;
  SE3 T_cw = SE3::Identity();
  FeatureSet features;
  DepthMeasurements depth;
  std::vector<Id> points;       // per keypoint: the map point it observes, or kNoId
  std::map<Id, int> covisible;  // keyframe id -> shared map points (only >= the edge threshold)
  Id parent = kNoId;            // spanning tree
  // Per keypoint: 1 when a segmentation of this keyframe's own frame, arriving after the keyframe
  // was made (async masking), put it on a dynamic object. Such keypoints never observe a point.
  std::vector<unsigned char> dynamic;
  // Made under a mask carried from an older frame (async masking) and its own segmentation has not
  // arrived yet: the points it created may lie on a person who moved past the carried mask, so
  // tracking does not use them (Map::usable_for_tracking) until mark_dynamic() has cleaned them or
  // release_awaiting() says that segmentation will not come. Set before add_keyframe(), changed only
  // by those two (the map counts awaiting keyframes); not saved in map files.
  bool awaiting_mask = false;
  // Place recognition (with a vocabulary): the keyframe's words and its direct index. A keyframe
  // with words is in its map's keyframe database.
  BowVector bow;
  FeatureVector words;
  // Keyframes joined to this one by a loop closure (both directions); essential-graph edges.
  std::set<Id> loop_edges;
  Eigen::Vector3d centre() const { return T_cw.inverse().translation(); }
  bool is_dynamic(std::size_t keypoint) const { return keypoint < dynamic.size() && dynamic[keypoint] != 0; }
};

// The ids a map gave the keyframes and points it took over from another (Map::absorb): old -> new.
struct MapRemap {
  std::map<Id, Id> keyframes;
  std::map<Id, Id> points;
};

// The id `id` was given in `remap` (kNoId when it was not carried over, or is kNoId).
Id remapped(const std::map<Id, Id>& remap, Id id);

class Map {
 public:
  static constexpr int kCovisibilityEdge = 15;  // shared points for a covisibility edge

  Id add_keyframe(KeyFrame keyframe);  // assigns the id
  Id add_point(MapPoint point);        // assigns the id
  // Map files (map/map_file.h): entities with the ids they were saved with, and the next ids.
  void restore_keyframe(KeyFrame keyframe);
  void restore_point(MapPoint point);
  void set_next_ids(Id next_keyframe, Id next_point);
  std::pair<Id, Id> next_ids() const { return {next_keyframe_, next_point_}; }
  // False (and nothing changes) when the keypoint is marked dynamic.
  bool add_observation(Id point, Id keyframe, int keypoint);
  // Marks the keyframe's keypoints inside `mask` (CV_8UC1, non-zero = dynamic, image pixels) as
  // dynamic and erases the points they observe; returns how many points were erased. Only the
  // first `considered` keypoints are looked at (the motion check appends the keypoints of regions
  // it confirmed static after those extracted outside the mask).
  std::size_t mark_dynamic(Id keyframe, const cv::Mat& mask,
                           std::size_t considered = std::numeric_limits<std::size_t>::max());
  // Marks the given keypoints of the keyframe dynamic and erases their points (a region the motion
  // check had used turned out to move); returns how many points were erased.
  std::size_t mark_keypoints_dynamic(Id keyframe, const std::vector<int>& keypoints);
  // A segmentation of frame `frame` arrived: keyframes made before it that still await their own
  // will not get it (the segmenter takes kept keyframes first, frames in order), so their points
  // are used from now on. Returns how many keyframes were released.
  std::size_t release_awaiting(std::size_t frame);
  // False for a point created by a keyframe that awaits its own segmentation.
  bool usable_for_tracking(Id point) const;
  // How strongly the point's keyframes establish it: kDepthObservationWeight for each keyframe that
  // measured its depth there (RGB-D depth or a stereo match: a 3-D observation), 1 for each that
  // saw it in one image only. ORB-SLAM counts stereo/RGB-D observations twice the same way; a point
  // that two keyframes saw with depth weighs as much as one that four saw without.
  int observation_weight(const MapPoint& point) const;
  static constexpr int kDepthObservationWeight = 2;
  // Some keyframe awaits its own segmentation (only with dynamic.hold_late_points).
  bool has_awaiting() const { return awaiting_ > 0; }
  void erase_point(Id point);
  void erase_keyframe(Id keyframe);  // reassigns its children in the spanning tree
  // Recomputes the covisibility edges of `keyframe` (both directions) and its parent.
  void update_connections(Id keyframe);
  // Merges `from` into `into` (same physical point seen twice).
  void replace_point(Id from, Id into);
  // Map merging (loop/map_merger.h): every keyframe and point of `other` moves into this map under
  // new ids (given in `other`'s id order, after this map's), carried into this map's frame by
  // T_this_other (x_this = T_this_other x_other); every cross-reference follows. `other` is left
  // empty, with a correction noted (work copied from it before is dropped, as after a loop).
  MapRemap absorb(Map& other, const SE3& T_this_other);
  // Moves the whole map rigidly into another frame: x' = T_new_old x, T_cw' = T_cw T_new_old^-1.
  void transform(const SE3& T_new_old);
  // Joins the spanning tree that holds `keyframe` to the one that holds `parent`: the path from
  // `keyframe` up to its root is reversed, so `keyframe` becomes that tree's root, and `parent`
  // becomes its parent. Nothing changes when both are in the same tree already (no cycles).
  void graft_tree(Id keyframe, Id parent);
  // The root of the spanning tree that holds `keyframe` (kNoId for an unknown keyframe).
  Id tree_root(Id keyframe) const;
  // Distances and normal from the observations, and the descriptor when the views changed since
  // it was chosen.
  void update_point_statistics(Id point, const std::vector<double>& scales);
  // The descriptor with the least median distance to the others (ORB-SLAM's choice); not empty.
  static cv::Mat central_descriptor(const std::vector<const unsigned char*>& descriptors);

  KeyFrame* keyframe(Id id);
  MapPoint* point(Id id);
  const KeyFrame* keyframe(Id id) const;
  const MapPoint* point(Id id) const;
  const std::map<Id, KeyFrame>& keyframes() const { return keyframes_.entries(); }
  const std::map<Id, MapPoint>& points() const { return points_.entries(); }
  // The `count` keyframes sharing most points with `id`, best first (ties by id).
  std::vector<Id> best_covisible(Id id, std::size_t count) const;
  // Whether the keyframe's covisible neighbours would still be joined to each other, through
  // points at least `min_shared` of them share directly, if it were erased. A keyframe that is the
  // only bridge between the keyframes before and after it (a fast turn: the next keyframe sees
  // only this one's points) splits the map in two when erased: bundle adjustment then has nothing
  // that ties the halves together, and a later loop correction breaks the map there.
  bool neighbours_linked_without(Id keyframe, int min_shared) const;
  // The map points the given keyframes observe, each once, in id order (a local map).
  std::vector<Id> points_seen_by(const std::set<Id>& keyframes) const;
  // The keyframes that look like the place `bow` shows (see place/keyframe_database.h), grouped
  // over covisible keyframes; `excluded` may be empty.
  std::vector<PlaceCandidate> place_candidates(const BowVector& bow, const PlaceQueryOptions& options,
                                               const KeyframeDatabase::Excluded& excluded = {}) const;
  std::size_t indexed_keyframes() const { return places_.size(); }
  // Counts the corrections that moved the map as a whole (loop closure, global BA). Work done on a
  // copy taken before a correction (local BA) must not be written back after it; tracking re-bases
  // its motion model on its reference keyframe. Read and raised under the map's mutex.
  std::uint64_t corrections() const { return corrections_; }
  void note_correction() { ++corrections_; }

  std::shared_mutex& mutex() const { return mutex_; }

 private:
  IdTable<KeyFrame> keyframes_;
  std::size_t awaiting_ = 0;  // keyframes with awaiting_mask
  IdTable<MapPoint> points_;
  KeyframeDatabase places_;
  Id next_keyframe_ = 0;
  Id next_point_ = 0;
  std::uint64_t corrections_ = 0;
  mutable std::shared_mutex mutex_;
};

// Two maps of the atlas joined by a merge (loop/map_merger.h): every keyframe of `from` moved into
// `into` under the ids in `keyframes` (old -> new); `from` stays in the atlas, empty, so map indices
// never change.
struct MapMerge {
  std::size_t from = 0;
  std::size_t into = 0;
  std::size_t frame = 0;  // the frame of the keyframe that found the merge
  std::map<Id, Id> keyframes;
};

// Several maps, one active: when tracking is lost for good and cannot relocalise, a new map starts,
// so a run never dies on tracking loss; relocalising into an older map makes it the active one
// again, and loop closing merges two maps that see the same place (MapMerge).
// The list of maps and their merge states are guarded by the atlas's own mutex (tracking may start
// a map while local mapping works on an older one); a Map's contents by the map's mutex.
// References to maps stay valid: a deque never moves its elements.
class Atlas {
 public:
  Atlas() { add_map(); }
  Map& active() {
    std::lock_guard lock(mutex_);
    return maps_[active_];
  }
  std::size_t active_index() const {
    std::lock_guard lock(mutex_);
    return active_;
  }
  // Tracking relocalised into another map: it becomes the active one. False (nothing changes) for
  // a map that is being merged into another or has been.
  bool set_active(std::size_t index);
  Map& map(std::size_t index) {
    std::lock_guard lock(mutex_);
    return maps_.at(index);
  }
  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return maps_.size();
  }
  // Maps not merged into another.
  std::size_t live_maps() const;
  // Map files: the loaded maps replace these (only before tracking starts).
  void replace_maps(std::deque<Map>&& maps, std::size_t active);
  Map& start_new_map();
  // Merging (the loop-closing stage only): begin_merge reserves `from` (false, and nothing
  // changes, when it is the active map, or either map is merged or being merged); from then on
  // tracking cannot make it active. finish_merge records the merge and marks `from` merged;
  // cancel_merge undoes begin_merge.
  bool begin_merge(std::size_t from, std::size_t into);
  void finish_merge(MapMerge merge);
  // The merge begun did not happen (its keyframes went meanwhile): `from` is live again.
  void cancel_merge(std::size_t from);
  // The map `map` was merged into, if it was.
  std::optional<std::size_t> merged_into(std::size_t map) const;
  // Where keyframe `id` of map `map` is now: followed through the merges since (the same pair
  // when there were none; kNoId when the merge did not carry the keyframe over).
  std::pair<std::size_t, Id> resolve(std::size_t map, Id id) const;
  // Only when no other thread runs (outputs, tests).
  const std::deque<Map>& maps() const { return maps_; }
  const std::vector<MapMerge>& merges() const { return merges_; }

 private:
  enum class MapState { Live, Merging, Merged };
  void add_map() {
    maps_.emplace_back();
    states_.push_back(MapState::Live);
  }

  std::deque<Map> maps_;
  std::vector<MapState> states_;  // per map
  std::vector<MapMerge> merges_;  // in the order they happened
  std::size_t active_ = 0;
  mutable std::mutex mutex_;
};

}  // namespace sp
