#pragma once
// The camera geometry a run sees, derived once from the camera section: the (undistorted or
// rectified) pinhole model features are expressed in, the projection model with bf, the stereo
// rig when there is one, and the depth below which features are "close" (get map points at once).
#include <optional>

#include "camera/pinhole.h"
#include "camera/stereo_rig.h"
#include "optim/reprojection.h"
#include "system/config.h"

namespace sp {

struct RunGeometry {
  PinholeCamera camera;
  ProjectionModel model;
  double baseline = 0.0;         // stereo baseline, or RGB-D's virtual baseline [m]
  std::optional<StereoRig> rig;  // stereo only
  double close_depth = 0.0;      // [m]
};

// Throws ConfigError for camera.type monocular (no depth: SLAM cannot run on it yet).
RunGeometry make_run_geometry(const SlamConfig& config);

}  // namespace sp
