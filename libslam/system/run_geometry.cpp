#include "system/run_geometry.h"

#include <algorithm>

#include "core/error.h"

namespace sp {

RunGeometry make_run_geometry(const SlamConfig& config) {
  const CameraOptions& camera = config.camera;
  if (camera.type == SensorType::Monocular) {
    throw ConfigError(
        "camera.type is 'monocular': Stillpoint's SLAM needs metric depth per frame (camera.type rgbd or stereo); "
        "a monocular mode does not exist yet. --dry-run and stillpoint-segment read monocular datasets.");
  }
  RunGeometry g;
  if (camera.type == SensorType::Stereo) {
    g.rig.emplace(camera);
    g.camera = g.rig->rectified();
    g.baseline = g.rig->baseline();
    g.close_depth = config.tracking.close_depth_baselines * g.baseline;
  } else {
    g.camera = PinholeCamera(camera.left, camera.width, camera.height);
    g.baseline = camera.virtual_baseline;
    const double close = config.tracking.rgbd_close_depth;
    g.close_depth = close > 0.0 ? std::min(close, camera.depth_far) : camera.depth_far;
  }
  const PinholeOptions& k = g.camera.intrinsics();
  g.model = ProjectionModel{k.fx, k.fy, k.cx, k.cy, k.fx * g.baseline};
  return g;
}

}  // namespace sp
