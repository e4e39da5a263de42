#include "camera/camera_options.h"

namespace sp {

const EnumNames<SensorType>& enum_names(SensorType) {
  static const EnumNames<SensorType> names{
      {SensorType::Rgbd, "rgbd"}, {SensorType::Stereo, "stereo"}, {SensorType::Monocular, "monocular"}};
  return names;
}

const char* primary_role(SensorType sensor) {
  switch (sensor) {
    case SensorType::Rgbd:
      return "colour";
    case SensorType::Stereo:
      return "left";
    case SensorType::Monocular:
      return "camera";
  }
  return "camera";
}

const char* secondary_role(SensorType sensor) {
  switch (sensor) {
    case SensorType::Rgbd:
      return "depth";
    case SensorType::Stereo:
      return "right";
    case SensorType::Monocular:
      return "";
  }
  return "";
}

void CameraOptions::check(Issues& issues, const std::string& prefix) const {
  if (depth_far <= depth_near) {
    issues.add(key_path(prefix, "depth_far"), std::to_string(depth_far),
               "greater than depth_near (" + std::to_string(depth_near) + ")");
  }
  if (type != SensorType::Stereo) return;
  if (rectified) {
    if (baseline <= 0.0) {
      issues.add(key_path(prefix, "baseline"), std::to_string(baseline), "a baseline > 0 [m] for rectified stereo");
    }
    return;
  }
  if (!right) {
    issues.add(key_path(prefix, "right"), "", "fx, fy, cx, cy of the right camera for raw stereo");
  }
  if (right_from_left.size() != 16) {
    issues.add(key_path(prefix, "right_from_left"), std::to_string(right_from_left.size()) + " numbers",
               "16 numbers (row-major 4x4 T_rl) for raw stereo");
  }
}

}  // namespace sp
