#pragma once
// Tracked camera poses of recent frames: the rotation prior of mask propagation. For a mask made
// in an earlier frame, rotation_homography() gives K R K^-1 of the camera's rotation from that
// frame to the constant-velocity prediction of the current one (MaskPropagator's CameraPrior).
// Written by tracking, read by frame preparation; both run on the tracking thread.
#include <map>

#include "camera/pinhole.h"
#include "core/se3.h"
#include "dynamic/mask_propagator.h"

namespace sp {

class PoseHistory {
 public:
  explicit PoseHistory(const PinholeOptions& k);
  void add(std::size_t frame, const SE3& T_cw);
  // Empty when the poses of `from`, `to - 1` are unknown.
  CameraPrior rotation_homography(std::size_t from, std::size_t to) const;

 private:
  static constexpr std::size_t kKept = 256;  // frames remembered (far more than any mask lag)
  Eigen::Matrix3d K_;
  std::map<std::size_t, SE3> poses_;
};

}  // namespace sp
