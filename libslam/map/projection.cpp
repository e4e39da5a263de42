#include "map/projection.h"

namespace sp {

std::optional<ProjectedPoint> project_map_point(const MapPoint& p, const SE3& T_cw, const Eigen::Vector3d& centre,
                                                const PinholeCamera& camera, const std::vector<double>& scales,
                                                const ProjectionFilter& filter) {
  if (p.descriptor.empty()) return std::nullopt;
  const Eigen::Vector3d p_c = T_cw * p.position;
  if (p_c.z() <= 0.0) return std::nullopt;
  const Eigen::Vector2d uv = camera.project_undistorted(p_c);
  if (!camera.in_image(uv)) return std::nullopt;
  const Eigen::Vector3d ray = p.position - centre;
  const double distance = ray.norm();
  if (filter.distance_margin > 0.0 && p.max_distance > 0 &&
      (distance < filter.distance_margin * p.min_distance || distance > p.max_distance / filter.distance_margin)) {
    return std::nullopt;
  }
  if (filter.min_viewing_cosine > -1.0 && ray.dot(p.normal) < filter.min_viewing_cosine * distance) {
    return std::nullopt;
  }
  const int level = predict_level(distance, p.reference_distance, p.reference_level, scale_step(scales),
                                  static_cast<int>(scales.size()));
  return ProjectedPoint{uv, level, p.descriptor.ptr(0)};
}

UnobservedMatches match_unobserved_points(const Map& map, Id target, const std::vector<Id>& points,
                                          const PinholeCamera& camera, const std::vector<double>& scales,
                                          double radius_px) {
  UnobservedMatches out;
  const KeyFrame* k = map.keyframe(target);
  if (!k) return out;
  std::vector<ProjectedPoint> projected;
  const Eigen::Vector3d centre = k->centre();
  for (Id id : points) {
    const MapPoint* p = map.point(id);
    if (!p || p->observations.count(target)) continue;
    if (const auto point = project_map_point(*p, k->T_cw, centre, camera, scales)) {
      projected.push_back(*point);
      out.ids.push_back(id);
    }
  }
  if (projected.empty()) return out;
  ProjectionSearchOptions search;
  search.radius = radius_px;
  search.max_distance = kStrictDistance;
  const KeypointGrid grid = keypoint_grid(k->features, cv::Size(camera.width(), camera.height()));
  out.matches = search_by_projection(projected, k->features, grid, scales, search);
  return out;
}

}  // namespace sp
