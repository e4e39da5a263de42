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

}  // namespace sp
