#pragma once
// `--save-features`: <out>/features.jsonl (docs/formats.md), what a viewer overlays on each image:
// per frame, its keypoints (outside the dynamic mask) and the map point each one tracked. JSON
// lines, one frame per line after a header line naming the format and its version, so a run that
// stops part-way leaves every frame it finished readable (run.json says whether it completed).
#include <filesystem>
#include <fstream>

#include "io/frame_view.h"

namespace sp {

inline constexpr int kFeatureLogVersion = 1;

class FeatureLog {
 public:
  // Throws Error when the file cannot be created.
  explicit FeatureLog(const std::filesystem::path& file);
  // Throws Error when the line cannot be written (disk full).
  void write(const FrameView& frame);

 private:
  std::filesystem::path file_;
  std::ofstream out_;
};

}  // namespace sp
