#include "dynamic/dynamic_options.h"

#include <filesystem>
#include <vector>

#include "core/strings.h"
#include "dynamic/coco_classes.h"

namespace sp {

namespace {
constexpr int kNetworkStride = 32;  // YOLO input sides must be multiples of the largest stride
}

const EnumNames<MaskSource>& enum_names(MaskSource) {
  static const EnumNames<MaskSource> names{
      {MaskSource::Yolo, "yolo"}, {MaskSource::Folder, "folder"}, {MaskSource::None, "none"}};
  return names;
}

const EnumNames<MaskPolicy>& enum_names(MaskPolicy) {
  static const EnumNames<MaskPolicy> names{{MaskPolicy::Sync, "sync"}, {MaskPolicy::Async, "async"}};
  return names;
}

const EnumNames<MaskPropagation>& enum_names(MaskPropagation) {
  static const EnumNames<MaskPropagation> names{
      {MaskPropagation::Dense, "dense"}, {MaskPropagation::Sparse, "sparse"}, {MaskPropagation::None, "none"}};
  return names;
}

const EnumNames<MotionCheckMode>& enum_names(MotionCheckMode) {
  static const EnumNames<MotionCheckMode> names{
      {MotionCheckMode::Off, "off"}, {MotionCheckMode::Instances, "instances"}, {MotionCheckMode::Full, "full"}};
  return names;
}

void MotionCheckOptions::check(Issues& issues, const std::string& prefix) const {
  if (moving_share > static_share) {
    issues.add(key_path(prefix, "moving_share"), std::to_string(moving_share),
               "at most static_share (" + std::to_string(static_share) + ")");
  }
}

void DynamicOptions::check(Issues& issues, const std::string& prefix) const {
  const std::vector<std::string> all(coco_class_names().begin(), coco_class_names().end());
  for (std::size_t i = 0; i < classes.size(); ++i) {
    if (coco_class_id(classes[i])) continue;
    const std::string suggestion = closest_match(classes[i], all);
    issues.add(key_path(prefix, "classes[" + std::to_string(i) + "]"), classes[i],
               "a COCO class name" + (suggestion.empty() ? "" : " (did you mean '" + suggestion + "'?)") +
                   "; the 80 names: " + join(all));
  }
  if (input_width % kNetworkStride != 0) {
    issues.add(key_path(prefix, "input_width"), std::to_string(input_width), "a multiple of 32");
  }
  if (input_height % kNetworkStride != 0) {
    issues.add(key_path(prefix, "input_height"), std::to_string(input_height), "a multiple of 32");
  }
  if (!enabled) return;
  if (source == MaskSource::Yolo && !std::filesystem::is_regular_file(model.value)) {
    issues.add(key_path(prefix, "model"), model.value.string(),
               std::string(model.value.empty() ? "set to" : "an existing file:") +
                   " a YOLO-seg ONNX model, because masking is on (dynamic.enabled: true, the default). The configs "
                   "in configs/ expect the models in ../shared/models beside the repository "
                   "(yolo11n-seg-320-dq.onnx; datasets/README.md says how to get or export one). To run without "
                   "masking: --set dynamic.enabled=false");
  }
  if (source == MaskSource::Folder && !std::filesystem::is_directory(mask_folder.value)) {
    issues.add(key_path(prefix, "mask_folder"), mask_folder.value.string(),
               "an existing folder of masks when source is folder");
  }
}

}  // namespace sp
