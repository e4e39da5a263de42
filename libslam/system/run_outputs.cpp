#include "system/run_outputs.h"

#include "io/trajectory.h"

namespace sp {

namespace {

constexpr int kMaxParentHops = 100000;  // a chain of culled keyframes longer than this is broken

// Final world pose of a keyframe, following culled keyframes through their parents.
std::optional<SE3> keyframe_pose(const Map& map, const std::map<Id, std::pair<Id, SE3>>& retired, Id id) {
  SE3 chain = SE3::Identity();
  for (int hops = 0; hops < kMaxParentHops; ++hops) {
    if (const KeyFrame* k = map.keyframe(id)) return chain * k->T_cw;
    const auto it = retired.find(id);
    if (it == retired.end()) return std::nullopt;
    chain = chain * it->second.second;
    id = it->second.first;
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

void write_trajectories(const std::filesystem::path& out, const Atlas& atlas, std::size_t main,
                        const std::vector<FramePlacement>& placements, const RetiredKeyframes& retired) {
  for (std::size_t m = 0; m < atlas.size(); ++m) {
    std::vector<StampedPose> poses;
    for (const FramePlacement& p : placements) {
      if (p.map != m) continue;
      const auto T_rw = keyframe_pose(atlas.maps()[m], retired[m], p.reference);
      if (T_rw) poses.push_back({p.stamp, (p.T_cr * *T_rw).inverse()});
    }
    const std::string suffix = m == main ? "" : "_map" + std::to_string(m);
    write_tum_trajectory(out / ("CameraTrajectory" + suffix + ".txt"), poses);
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
