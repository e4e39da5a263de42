#pragma once
// Where per-frame exclusion masks come from. The extractor only sees an ExclusionMask; the source
// decides which pixels are dynamic.
//   - FolderMasks: one PNG per frame, named like the frame's image file (the simulator's
//     ground-truth instance masks, or masks computed offline); any non-zero pixel is excluded.
//   - none: no mask.
//   - YoloSegMasker (dynamic/yolo_masker.h): YOLO-seg through OpenCV DNN, each frame waiting for
//     its own mask (the sync policy).
#include <filesystem>
#include <memory>
#include <string>

#include "dynamic/dynamic_options.h"
#include "feature/exclusion_mask.h"

namespace sp {

class MaskSourceBase {
 public:
  virtual ~MaskSourceBase() = default;
  // The mask for the frame whose primary image is `image_path` (decoded: `image`); empty for none.
  virtual ExclusionMask mask_for(const std::filesystem::path& image_path, const cv::Mat& image) = 0;
};

class FolderMasks final : public MaskSourceBase {
 public:
  FolderMasks(std::filesystem::path folder, int dilation_px);
  // Throws DatasetError when the mask file is missing, unreadable or of the wrong size.
  ExclusionMask mask_for(const std::filesystem::path& image_path, const cv::Mat& image) override;

 private:
  std::filesystem::path folder_;
  int dilation_px_;
};

// The source the `dynamic` section asks for; nullptr when masking is off. Throws ConfigError for
// a source this build cannot provide.
std::unique_ptr<MaskSourceBase> make_mask_source(const DynamicOptions& options);

}  // namespace sp
