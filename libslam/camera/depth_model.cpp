#include "camera/depth_model.h"

namespace sp {

DepthModel DepthModel::from_rgbd(const CameraOptions& camera) {
  return DepthModel(camera.depth_factor, camera.depth_near, camera.depth_far, camera.left.fx * camera.virtual_baseline);
}

}  // namespace sp
