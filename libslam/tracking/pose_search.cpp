#include "tracking/pose_search.h"

#include <algorithm>

#include "feature/matcher.h"
#include "map/projection.h"
#include "optim/pose_optimizer.h"

namespace sp {

namespace {

constexpr double kMinViewingCosine = 0.5;  // a point seen at more than 60 deg off its normal is skipped
constexpr double kDistanceMargin = 0.8;    // scale-invariance range widened by 20 % each way

}  // namespace

PoseSearch::PoseSearch(const ProjectionModel& model, const PinholeCamera& camera, std::vector<double> scales)
    : model_(model), camera_(camera), scales_(std::move(scales)) {}

std::size_t PoseSearch::match_by_projection(const TrackingFrame& frame, const std::vector<Id>& candidates,
                                            const Map& map, const SE3& T_cw, double radius, std::vector<Id>& matched,
                                            const std::vector<float>* candidate_angles) const {
  std::vector<bool> taken(matched.size(), false);
  std::vector<Id> already;
  for (std::size_t i = 0; i < matched.size(); ++i) {
    if (matched[i] != kNoId) {
      taken[i] = true;
      already.push_back(matched[i]);
    }
  }
  std::sort(already.begin(), already.end());
  std::vector<ProjectedPoint> projected;
  std::vector<Id> ids;
  std::vector<float> angles;  // of the projected points, with candidate_angles
  const Eigen::Vector3d centre = T_cw.inverse().translation();
  const ProjectionFilter filter{kDistanceMargin, kMinViewingCosine};
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const Id id = candidates[c];
    if (std::binary_search(already.begin(), already.end(), id)) continue;
    const MapPoint* p = map.point(id);
    if (!p) continue;
    if (const auto point = project_map_point(*p, T_cw, centre, camera_, scales_, filter)) {
      projected.push_back(*point);
      ids.push_back(id);
      if (candidate_angles) angles.push_back((*candidate_angles)[c]);
    }
  }
  if (projected.empty()) return 0;
  const KeypointGrid grid = keypoint_grid(frame.features, cv::Size(camera_.width(), camera_.height()));
  ProjectionSearchOptions search;
  search.radius = radius;
  std::vector<Match> found = search_by_projection(projected, frame.features, grid, scales_, search);
  if (candidate_angles) {
    std::vector<float> rotations;
    rotations.reserve(found.size());
    for (const Match& m : found) {
      rotations.push_back(frame.features.keypoints[static_cast<std::size_t>(m.train)].angle -
                          angles[static_cast<std::size_t>(m.query)]);
    }
    found = filter_by_rotation(found, rotations);
  }
  std::size_t added = 0;
  for (const Match& m : found) {
    if (taken[static_cast<std::size_t>(m.train)]) continue;
    matched[static_cast<std::size_t>(m.train)] = ids[static_cast<std::size_t>(m.query)];
    ++added;
  }
  return added;
}

bool PoseSearch::agrees(const TrackingFrame& frame, std::size_t i, const Eigen::Vector3d& X_w, const SE3& T_cw) const {
  const Eigen::Vector3d p = T_cw * X_w;
  if (p.z() <= 0.0) return false;
  const bool stereo = frame.depth.has(i);
  double predicted[3];
  project(model_, p, stereo ? 3 : 2, predicted, nullptr);
  const Eigen::Vector2d& uv = frame.features.undistorted[i];
  double error = (predicted[0] - uv.x()) * (predicted[0] - uv.x()) + (predicted[1] - uv.y()) * (predicted[1] - uv.y());
  if (stereo) error += (predicted[2] - frame.depth.right_u[i]) * (predicted[2] - frame.depth.right_u[i]);
  const double sigma = scales_[static_cast<std::size_t>(frame.features.keypoints[i].octave)];
  return error / (sigma * sigma) <= (stereo ? kChi2Stereo95 : kChi2Mono95);
}

std::size_t PoseSearch::optimize(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                                 const PosePrior* prior) const {
  std::vector<PoseObservation> observations;
  std::vector<std::size_t> keypoints;
  for (std::size_t i = 0; i < matched.size(); ++i) {
    const MapPoint* p = matched[i] == kNoId ? nullptr : map.point(matched[i]);
    if (!p) {
      matched[i] = kNoId;
      continue;
    }
    Measurement m;
    m.uv = frame.features.undistorted[i];
    m.right_u = frame.depth.has(i) ? frame.depth.right_u[i] : -1.0;
    m.sigma = scales_[static_cast<std::size_t>(frame.features.keypoints[i].octave)];
    observations.push_back({p->position, m});
    keypoints.push_back(i);
  }
  if (observations.size() < 3) {
    std::fill(matched.begin(), matched.end(), kNoId);
    return 0;
  }
  const PoseResult result = optimize_pose(T_cw, observations, model_, PoseOptimizerOptions{}, prior);
  T_cw = result.T_cw;
  for (std::size_t o = 0; o < observations.size(); ++o) {
    if (!result.inlier[o]) matched[keypoints[o]] = kNoId;
  }
  return result.inliers;
}

}  // namespace sp
