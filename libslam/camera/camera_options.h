#pragma once
// Options of the `camera` config section: intrinsics, distortion, depth model and stereo geometry.
#include <optional>
#include <string>
#include <vector>

#include "core/options.h"

namespace sp {

// Monocular is a dataset kind (one camera, no depth): the converter, the dataset readers, --dry-run
// and stillpoint-segment carry it; SLAM refuses it (make_run_geometry) until a monocular mode exists.
enum class SensorType { Rgbd, Stereo, Monocular };
const EnumNames<SensorType>& enum_names(SensorType);

// What the dataset's images are called in messages: "colour"/"depth", "left"/"right", "camera"/"".
const char* primary_role(SensorType sensor);
const char* secondary_role(SensorType sensor);

// Pinhole intrinsics with radial-tangential (Brown-Conrady, OpenCV order k1 k2 p1 p2 k3) distortion.
struct PinholeOptions {
  double fx = 0.0;  // focal length along x [px]
  double fy = 0.0;  // focal length along y [px]
  double cx = 0.0;  // principal point x [px]
  double cy = 0.0;  // principal point y [px]
  double k1 = 0.0;  // radial distortion, r^2 term
  double k2 = 0.0;  // radial distortion, r^4 term
  double p1 = 0.0;  // tangential distortion
  double p2 = 0.0;  // tangential distortion
  double k3 = 0.0;  // radial distortion, r^6 term

  bool has_distortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }

  template <class V>
  void visit(V& v) {
    v("fx", fx, Spec("focal length along x [px]").required().positive());
    v("fy", fy, Spec("focal length along y [px]").required().positive());
    v("cx", cx, Spec("principal point x [px]").required());
    v("cy", cy, Spec("principal point y [px]").required());
    v("k1", k1, Spec("radial distortion coefficient of r^2"));
    v("k2", k2, Spec("radial distortion coefficient of r^4"));
    v("p1", p1, Spec("tangential distortion coefficient p1"));
    v("p2", p2, Spec("tangential distortion coefficient p2"));
    v("k3", k3, Spec("radial distortion coefficient of r^6"));
  }
  void check(Issues&, const std::string&) const {}
};

struct CameraOptions {
  SensorType type =
      SensorType::Rgbd;  // rgbd: colour + registered depth; stereo: left/right pair; monocular: one camera
  int width = 0;         // image width [px]
  int height = 0;        // image height [px]
  double fps = 30.0;     // nominal frame rate [Hz]
  PinholeOptions left;   // the colour camera (RGB-D) or the left camera (stereo)

  // RGB-D only.
  double depth_factor = 5000.0;    // raw depth units per metre (TUM and Bonn: 5000 for 16-bit PNG)
  double virtual_baseline = 0.08;  // [m] baseline of the virtual right camera, u_R = u - fx*b/z

  // Both: depths outside [depth_near, depth_far] are treated as missing.
  double depth_near = 0.1;  // [m]
  double depth_far = 10.0;  // [m]

  // Stereo only.
  bool rectified = true;                // true: pairs are already rectified (KITTI, simulator)
  double baseline = 0.0;                // [m] rectified pairs: distance between the optical centres
  std::optional<PinholeOptions> right;  // raw pairs: the right camera
  std::vector<double> right_from_left;  // raw pairs: T_rl row-major 4x4, p_right = T_rl * p_left

  template <class V>
  void visit(V& v) {
    v("type", type, Spec("sensor: rgbd, stereo or monocular (monocular: datasets only, no SLAM)").required());
    v("width", width, Spec("image width [px]").required().positive());
    v("height", height, Spec("image height [px]").required().positive());
    v("fps", fps,
      Spec("nominal frame rate [Hz]; a dataset whose frames come 20 % faster or slower is named").positive());
    left.visit(v);
    v("depth_factor", depth_factor, Spec("rgbd: raw depth units per metre").positive());
    v("virtual_baseline", virtual_baseline,
      Spec("rgbd: baseline of the virtual right camera [m] (u_R = u - fx*b/z)").positive());
    v("depth_near", depth_near, Spec("nearest valid depth [m]").non_negative());
    v("depth_far", depth_far, Spec("farthest valid depth [m]").positive());
    v("rectified", rectified, Spec("stereo: images are already rectified"));
    v("baseline", baseline, Spec("stereo, rectified: baseline [m]").non_negative());
    v.section("right", right, "stereo, raw: intrinsics and distortion of the right camera");
    v("right_from_left", right_from_left,
      Spec("stereo, raw: T_rl, row-major 4x4 (16 numbers), p_right = T_rl * p_left"));
  }
  void check(Issues& issues, const std::string& prefix) const;
};

}  // namespace sp
