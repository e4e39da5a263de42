#pragma once
// The 80 COCO class names in the index order of YOLO models trained on COCO.
#include <array>
#include <optional>
#include <string>

namespace sp {

inline constexpr std::size_t kCocoClassCount = 80;
const std::array<const char*, kCocoClassCount>& coco_class_names();
// Index of a COCO class name, nullopt when it is not one.
std::optional<int> coco_class_id(const std::string& name);

}  // namespace sp
