#include "dynamic/mask_source.h"

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "dynamic/yolo_masker.h"

namespace sp {

FolderMasks::FolderMasks(std::filesystem::path folder, int dilation_px)
    : folder_(std::move(folder)), dilation_px_(dilation_px) {
  if (!std::filesystem::is_directory(folder_)) {
    throw ConfigError("dynamic.mask_folder: " + folder_.string() + " is not a folder");
  }
}

ExclusionMask FolderMasks::mask_for(const std::filesystem::path& image_path, const cv::Mat& image) {
  const cv::Size size = image.size();
  const std::filesystem::path file = folder_ / (image_path.stem().string() + ".png");
  if (!std::filesystem::is_regular_file(file)) {
    throw DatasetError(file.string() + ": no mask for frame " + image_path.filename().string());
  }
  const cv::Mat pixels = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (pixels.empty()) throw DatasetError(file.string() + ": cannot be decoded as a mask image");
  if (pixels.size() != size) {
    throw DatasetError(file.string() + ": mask is " + std::to_string(pixels.cols) + "x" + std::to_string(pixels.rows) +
                       ", expected the image's " + std::to_string(size.width) + "x" + std::to_string(size.height));
  }
  return ExclusionMask(pixels).dilated(dilation_px_);
}

std::unique_ptr<MaskSourceBase> make_mask_source(const DynamicOptions& options) {
  if (!options.enabled || options.source == MaskSource::None) return nullptr;
  if (options.source == MaskSource::Folder) {
    return std::make_unique<FolderMasks>(options.mask_folder.value, options.dilation_px);
  }
  if (options.policy == MaskPolicy::Async) {
    throw ConfigError("dynamic.policy 'async' is not part of this build yet; use dynamic.policy: sync");
  }
  return std::make_unique<YoloSegMasker>(options);
}

}  // namespace sp
