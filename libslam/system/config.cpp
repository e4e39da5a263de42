#include "system/config.h"

#include <fstream>

#include "core/error.h"
#include "io/yaml_options.h"

namespace sp {

namespace {

// ORB-SLAM2/3 settings are OpenCV YAML files whose first line is this directive.
constexpr const char* kOpenCvYamlDirective = "%YAML:1.0";

// An ORB-SLAM settings file given as a config gets the command that converts it, not a list of
// unknown keys.
void reject_orbslam_settings(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  if (first.rfind(kOpenCvYamlDirective, 0) != 0) return;
  throw ConfigError(path.string() +
                    ": this is an OpenCV/ORB-SLAM settings file (it starts with %YAML:1.0), not a stillpoint-slam "
                    "config; convert it with: stillpoint config import " +
                    path.string() + " --out my.yaml");
}

}  // namespace

SlamConfig load_config(const std::filesystem::path& path, const std::vector<std::string>& overrides,
                       const std::filesystem::path& override_base) {
  reject_orbslam_settings(path);
  return read_options_file<SlamConfig>(path, overrides, override_base);
}

namespace {

std::string ignored(const char* key, const std::string& why) { return std::string(key) + " is ignored " + why; }

void camera_ignored(const CameraOptions& camera, std::vector<std::string>& out) {
  const CameraOptions defaults;
  if (camera.type == SensorType::Rgbd) {
    const std::string why = "for rgbd (a stereo-only key)";
    if (camera.rectified != defaults.rectified) out.push_back(ignored("camera.rectified", why));
    if (camera.baseline != defaults.baseline) out.push_back(ignored("camera.baseline", why));
    if (camera.right) out.push_back(ignored("camera.right", why));
    if (!camera.right_from_left.empty()) out.push_back(ignored("camera.right_from_left", why));
    return;
  }
  const std::string why = "for " + enum_to_string(camera.type) + " (an rgbd-only key)";
  if (camera.depth_factor != defaults.depth_factor) out.push_back(ignored("camera.depth_factor", why));
  if (camera.virtual_baseline != defaults.virtual_baseline) out.push_back(ignored("camera.virtual_baseline", why));
}

void dynamic_ignored(const DynamicOptions& dynamic, std::vector<std::string>& out) {
  const bool masking = dynamic.enabled && dynamic.source != MaskSource::None;
  if (!masking && dynamic.motion_check != MotionCheckMode::Off) {
    out.push_back(ignored("dynamic.motion_check", "without masking (dynamic.enabled: false or source: none)"));
  }
  if (!dynamic.enabled || dynamic.source != MaskSource::Folder) return;
  const DynamicOptions defaults;
  const std::string why = "with dynamic.source: folder (the masks are read, not computed)";
  if (dynamic.classes != defaults.classes) out.push_back(ignored("dynamic.classes", why));
  if (dynamic.confidence != defaults.confidence) out.push_back(ignored("dynamic.confidence", why));
  if (dynamic.nms_iou != defaults.nms_iou) out.push_back(ignored("dynamic.nms_iou", why));
  if (dynamic.mask_threshold != defaults.mask_threshold) out.push_back(ignored("dynamic.mask_threshold", why));
}

}  // namespace

std::vector<std::string> ignored_settings(const SlamConfig& config) {
  std::vector<std::string> out;
  camera_ignored(config.camera, out);
  dynamic_ignored(config.dynamic, out);
  return out;
}

std::string config_to_yaml(const SlamConfig& config) { return options_to_yaml(config); }

}  // namespace sp
