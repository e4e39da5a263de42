#pragma once
// The whole run configuration: one YAML file with one section per module. Sections not listed
// here (output) arrive with the modules that own them; until then such a key is reported as
// unknown, like any other.
#include <filesystem>
#include <string>
#include <vector>

#include "camera/camera_options.h"
#include "dynamic/dynamic_options.h"
#include "feature/orb_options.h"
#include "io/dataset_options.h"
#include "loop/loop_options.h"
#include "mapping/mapping_options.h"
#include "place/place_options.h"
#include "tracking/tracking_options.h"

namespace sp {

struct SlamConfig {
  DatasetOptions dataset;
  CameraOptions camera;
  OrbOptions orb;
  DynamicOptions dynamic;
  TrackingOptions tracking;
  MappingOptions mapping;
  PlaceOptions place;
  LoopOptions loop;

  template <class V>
  void visit(V& v) {
    v.section("dataset", dataset, "how the dataset folder is read");
    v.section("camera", camera, "camera model, depth and stereo geometry");
    v.section("orb", orb, "ORB feature extraction");
    v.section("dynamic", dynamic, "masking of dynamic objects");
    v.section("tracking", tracking, "frame tracking and keyframe decisions");
    v.section("mapping", mapping, "local mapping: culling, triangulation, local BA");
    v.section("place", place, "place recognition: vocabulary, keyframe database, relocalisation");
    v.section("loop", loop, "loop closing: detection, verification, essential graph, global BA");
  }
  void check(Issues&, const std::string&) const {}
};

// Reads and validates a config file; throws ConfigError listing every problem with its line.
// overrides: "section.key=value" strings applied before validation (`--set`).
// override_base: where relative paths among the overrides resolve (empty: the working directory).
SlamConfig load_config(const std::filesystem::path& path, const std::vector<std::string>& overrides = {},
                       const std::filesystem::path& override_base = {});
// Settings that the configuration gives but this run will not use, one message each ("camera.baseline
// is ignored for rgbd"): stereo-only camera keys in an RGB-D config and the reverse, and the YOLO
// keys with masks from a folder. A key counts as given when its value differs from the default.
std::vector<std::string> ignored_settings(const SlamConfig& config);
// The resolved configuration as commented YAML (what --print-config shows).
std::string config_to_yaml(const SlamConfig& config);

}  // namespace sp
