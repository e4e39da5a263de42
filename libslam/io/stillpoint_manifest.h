#pragma once
// The manifest of our own dataset layout (docs/formats.md), read with the options mechanism.
#include <string>

#include "camera/camera_options.h"
#include "core/options.h"

namespace sp {

inline constexpr const char* kStillpointManifest = "dataset.yaml";
inline constexpr const char* kStillpointFormatName = "stillpoint-dataset";
inline constexpr int kStillpointFormatVersion = 1;

struct StillpointManifest {
  std::string format;  // must be "stillpoint-dataset"
  int version = kStillpointFormatVersion;
  SensorType sensor = SensorType::Stereo;
  std::string frames = "frames.txt";  // "timestamp primary secondary" ("timestamp image": monocular), relative
  std::string groundtruth;            // TUM-format trajectory, relative; "" when none
  std::string camera_config;          // a SLAM config for this camera, relative; "" when none

  template <class V>
  void visit(V& v) {
    v("format", format, Spec("format name, always 'stillpoint-dataset'").required());
    v("version", version, Spec("format version").range(1, kStillpointFormatVersion));
    v("sensor", sensor, Spec("rgbd (colour + depth), stereo (left + right) or monocular (one camera)").required());
    v("frames", frames, Spec("frame list: 'timestamp primary secondary' per line ('timestamp image': monocular)"));
    v("groundtruth", groundtruth, Spec("ground-truth trajectory in TUM format (optional)"));
    v("camera_config", camera_config, Spec("SLAM config YAML for this camera (optional)"));
  }
  void check(Issues& issues, const std::string& prefix) const {
    if (format != kStillpointFormatName) {
      issues.add(key_path(prefix, "format"), format, std::string("'") + kStillpointFormatName + "'");
    }
  }
};

}  // namespace sp
