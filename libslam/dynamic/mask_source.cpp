#include "dynamic/mask_source.h"

#include <array>
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "dynamic/yolo_masker.h"

namespace sp {

FolderMasks::FolderMasks(std::filesystem::path folder) : folder_(std::move(folder)) {
  if (!std::filesystem::is_directory(folder_)) {
    throw ConfigError("dynamic.mask_folder: " + folder_.string() + " is not a folder");
  }
}

Segmentation FolderMasks::segment(const FrameImage& frame) {
  const auto started = std::chrono::steady_clock::now();
  const cv::Size size = frame.image.size();
  const std::filesystem::path file = folder_ / (frame.path.stem().string() + ".png");
  if (!std::filesystem::is_regular_file(file)) {
    throw DatasetError(file.string() + ": no mask for frame " + frame.path.filename().string());
  }
  const cv::Mat pixels = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (pixels.empty()) throw DatasetError(file.string() + ": cannot be decoded as a mask image");
  if (pixels.size() != size) {
    throw DatasetError(file.string() + ": mask is " + std::to_string(pixels.cols) + "x" + std::to_string(pixels.rows) +
                       ", expected the image's " + std::to_string(size.width) + "x" + std::to_string(size.height));
  }
  Segmentation result;
  cv::compare(pixels, 0, result.dynamic_mask, cv::CMP_GT);
  constexpr int kValues = 256;
  std::array<bool, kValues> present{};
  for (int y = 0; y < pixels.rows; ++y) {
    const unsigned char* row = pixels.ptr<unsigned char>(y);
    for (int x = 0; x < pixels.cols; ++x) present[row[x]] = true;
  }
  for (int value = 1; value < kValues; ++value) {
    if (!present[static_cast<std::size_t>(value)]) continue;
    Instance instance;
    cv::compare(pixels, value, instance.mask, cv::CMP_EQ);
    instance.class_name = "mask " + std::to_string(value);
    instance.score = 1.0f;
    instance.box = cv::boundingRect(instance.mask);
    result.instances.push_back(std::move(instance));
  }
  result.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  return result;
}

std::unique_ptr<MaskSourceBase> make_mask_source(const DynamicOptions& options) {
  if (!options.enabled || options.source == MaskSource::None) return nullptr;
  if (options.source == MaskSource::Folder) return std::make_unique<FolderMasks>(options.mask_folder.value);
  return std::make_unique<YoloSegMasker>(options);
}

}  // namespace sp
