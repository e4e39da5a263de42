#pragma once
// How raw depth images map to metres, which depths are trusted, and the virtual right coordinate
// that lets RGB-D points use the same stereo residual as real stereo (u_R = u - bf / z, with
// bf = fx * baseline of a virtual camera to the right).
#include <cstdint>

#include "camera/camera_options.h"

namespace sp {

class DepthModel {
 public:
  DepthModel() = default;
  DepthModel(double depth_factor, double near, double far, double bf)
      : factor_(depth_factor), near_(near), far_(far), bf_(bf) {}
  // From an RGB-D camera section: bf = fx * virtual_baseline.
  static DepthModel from_rgbd(const CameraOptions& camera);

  // Metres of a raw 16-bit value; 0 (no measurement) stays 0.
  double metres(std::uint16_t raw) const { return raw / factor_; }
  bool valid(double z) const { return z >= near_ && z <= far_ && z > 0.0; }
  double virtual_right(double u, double z) const { return u - bf_ / z; }
  double bf() const { return bf_; }
  double factor() const { return factor_; }
  double near() const { return near_; }
  double far() const { return far_; }

 private:
  double factor_ = 5000.0;
  double near_ = 0.1;
  double far_ = 10.0;
  double bf_ = 0.0;
};

}  // namespace sp
