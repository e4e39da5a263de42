#include "place/place_options.h"

#include <filesystem>

namespace sp {

void PlaceOptions::check(Issues& issues, const std::string& prefix) const {
  if (!vocabulary.empty() && !std::filesystem::is_regular_file(vocabulary.value)) {
    issues.add(key_path(prefix, "vocabulary"), vocabulary.value.string(),
               "an existing vocabulary file (ORB-SLAM's ORBvoc.txt or a stillpoint-vocab .spvoc; the configs in "
               "configs/ use configs/vocabulary/stillpoint_k10L4.spvoc), or empty to run without place recognition");
  }
}

}  // namespace sp
