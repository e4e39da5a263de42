#include "system/run_geometry.h"

namespace sp {

RunGeometry make_run_geometry(const SlamConfig& config) {
  const CameraOptions& camera = config.camera;
  RunGeometry g;
  if (camera.type == SensorType::Stereo) {
    g.rig.emplace(camera);
    g.camera = g.rig->rectified();
    g.baseline = g.rig->baseline();
    g.close_depth = config.tracking.close_depth_baselines * g.baseline;
  } else {
    g.camera = PinholeCamera(camera.left, camera.width, camera.height);
    g.baseline = camera.virtual_baseline;
    g.close_depth = camera.depth_far;
  }
  const PinholeOptions& k = g.camera.intrinsics();
  g.model = ProjectionModel{k.fx, k.fy, k.cx, k.cy, k.fx * g.baseline};
  return g;
}

}  // namespace sp
