#include "system/run_outputs.h"

#include "io/trajectory.h"

namespace sp {

namespace {

constexpr int kMaxParentHops = 100000;  // a chain of culled keyframes longer than this is broken

// Where keyframe `id` of map `map` is at the end and its final pose T_cw, followed through culled
// keyframes (to the keyframe each was anchored on) and merges (into the map that took it), in
// whatever order they came.
std::optional<std::pair<std::size_t, SE3>> keyframe_pose(const Atlas& atlas, const RetiredKeyframes& retired,
                                                         std::size_t map, Id id) {
  SE3 chain = SE3::Identity();
  for (int hops = 0; hops < kMaxParentHops; ++hops) {
    if (const KeyFrame* k = atlas.maps()[map].keyframe(id)) return std::pair{map, chain * k->T_cw};
    if (map < retired.size()) {
      if (const auto it = retired[map].find(id); it != retired[map].end()) {
        chain = chain * it->second.second;
        id = it->second.first;
        continue;
      }
    }
    const auto [into, moved] = atlas.resolve(map, id);
    if (into == map || moved == kNoId) return std::nullopt;
    map = into;
    id = moved;
  }
  return std::nullopt;
}

std::size_t main_map(const Atlas& atlas) {
  std::size_t main = 0;
  for (std::size_t m = 0; m < atlas.size(); ++m) {
    if (atlas.maps()[m].keyframes().size() > atlas.maps()[main].keyframes().size()) main = m;
  }
  return main;
}

// One trajectory per map that was not merged away (frames tracked in a map merged into another are
// in that one's).
void write_trajectories(const std::filesystem::path& out, const Atlas& atlas, std::size_t main,
                        const std::vector<FramePlacement>& placements, const RetiredKeyframes& retired) {
  std::vector<std::vector<StampedPose>> poses(atlas.size());
  for (const FramePlacement& p : placements) {
    if (const auto found = keyframe_pose(atlas, retired, p.map, p.reference))
      poses[found->first].push_back({p.stamp, (p.T_cr * found->second).inverse()});
  }
  for (std::size_t m = 0; m < atlas.size(); ++m) {
    if (atlas.merged_into(m)) continue;
    const std::string suffix = m == main ? "" : "_map" + std::to_string(m);
    write_tum_trajectory(out / ("CameraTrajectory" + suffix + ".txt"), poses[m]);
    std::vector<StampedPose> keyframes;
    for (const auto& [id, k] : atlas.maps()[m].keyframes()) keyframes.push_back({k.stamp, k.T_cw.inverse()});
    write_tum_trajectory(out / ("KeyFrameTrajectory" + suffix + ".txt"), keyframes);
  }
}

void write_map(const std::filesystem::path& path, const Map& map) {
  std::vector<Eigen::Vector3d> points, centres;
  for (const auto& [id, p] : map.points()) points.push_back(p.position);
  for (const auto& [id, k] : map.keyframes()) centres.push_back(k.centre());
  write_map_ply(path, points, centres);
}

}  // namespace

void write_run_outputs(const std::filesystem::path& out, const Atlas& atlas,
                       const std::vector<FramePlacement>& placements, const RetiredKeyframes& retired,
                       RunRecord& record) {
  const std::size_t main = main_map(atlas);
  record.summary.main_map = main;
  write_trajectories(out, atlas, main, placements, retired);
  write_map(out / "map.ply", atlas.maps()[main]);
  write_run_record(out / "run.json", record);
}

}  // namespace sp
