#pragma once
// Map points projected into a camera pose for a search by projection (tracking's search of the
// last frame's and the local map's points, local mapping's fusion): the same tests in one place.
#include <optional>
#include <vector>

#include "camera/pinhole.h"
#include "feature/matcher.h"
#include "map/map.h"

namespace sp {

struct ProjectionFilter {
  // Scale invariance: skip a point seen from outside [margin * min, max / margin] of the distances
  // it can be detected at (0: no distance test).
  double distance_margin = 0.0;
  // Skip a point whose viewing ray is more than acos(min_viewing_cosine) off its normal (-1: none).
  double min_viewing_cosine = -1.0;
};

// Where `p` lands in the undistorted image of a camera at T_cw (centre: the camera centre in the
// world), with its predicted pyramid level; nullopt behind the camera, outside the image, or
// filtered out. `scales`: the pyramid's per-level scales.
std::optional<ProjectedPoint> project_map_point(const MapPoint& p, const SE3& T_cw, const Eigen::Vector3d& centre,
                                                const PinholeCamera& camera, const std::vector<double>& scales,
                                                const ProjectionFilter& filter = {});

// Fusion's search (local mapping, loop closing): the points of `points` that keyframe `target`
// does not observe yet, projected into it, matched to its keypoints within `radius_px` (x the
// level scale) at the strict descriptor distance. A match's query indexes `ids`, its train is the
// keypoint. Empty when the keyframe is gone or nothing lands in its image.
struct UnobservedMatches {
  std::vector<Id> ids;
  std::vector<Match> matches;
};
UnobservedMatches match_unobserved_points(const Map& map, Id target, const std::vector<Id>& points,
                                          const PinholeCamera& camera, const std::vector<double>& scales,
                                          double radius_px);

}  // namespace sp
