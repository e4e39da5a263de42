#include "system/vocabulary_data.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "core/error.h"
#include "dynamic/pose_history.h"
#include "system/dataset_check.h"
#include "system/frame_preparation.h"
#include "system/run_geometry.h"

namespace sp {
namespace {

bool is_image_file(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static const char* known[] = {".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".pgm", ".tif", ".tiff"};
  return std::any_of(std::begin(known), std::end(known), [&](const char* e) { return extension == e; });
}

void add_dataset(const SlamConfig& config, const std::filesystem::path& dataset, const VocabularyDataOptions& options,
                 VocabularyData& data) {
  SlamConfig sync = config;
  sync.dynamic.policy = MaskPolicy::Sync;  // every training frame with its own mask
  const FrameSource source(open_dataset(sync, dataset, {}), cv::Size(sync.camera.width, sync.camera.height));
  FrameReader reader(source, sync.dataset.on_bad_frame, {0, options.max_per_source, options.every});
  const RunGeometry geometry = make_run_geometry(sync);
  const OrbExtractor extractor(sync.orb, geometry.camera);
  const std::unique_ptr<DynamicMasker> masker = make_dynamic_masker(sync.dynamic, false);
  const PoseHistory poses(geometry.camera.intrinsics());
  const FramePreparation preparation(sync, geometry, extractor, source, masker.get(), poses, {});
  std::size_t frames = 0;
  while (const auto frame = reader.next()) {
    const PreparedFrame prepared = preparation.process(*frame);
    data.descriptors.push_back(prepared.tracking.features.descriptors.clone());
    data.features += prepared.tracking.features.size();
    data.masked_corners += prepared.tracking.features.masked_out;
    ++frames;
  }
  spdlog::info("{}: {} frames{}", dataset.string(), frames, masker ? " (masked)" : "");
}

// The image's own camera: only its size matters for descriptors (no undistortion).
PinholeCamera camera_of_size(cv::Size size) {
  PinholeOptions intrinsics;
  intrinsics.fx = intrinsics.fy = std::max(size.width, size.height);
  intrinsics.cx = size.width / 2.0;
  intrinsics.cy = size.height / 2.0;
  return PinholeCamera(intrinsics, size.width, size.height);
}

void add_image_folder(const OrbOptions& orb, const std::filesystem::path& folder, const VocabularyDataOptions& options,
                      VocabularyData& data) {
  const std::vector<std::filesystem::path> all = image_files(folder);
  std::vector<std::filesystem::path> files;
  for (std::size_t i = 0; i < all.size() && files.size() < options.max_per_source; i += options.every) {
    files.push_back(all[i]);
  }
  std::vector<cv::Mat> descriptors(files.size());
  std::vector<std::string> errors(files.size());
  std::atomic<std::size_t> next{0};
  std::mutex extractors_mutex;
  std::map<std::pair<int, int>, std::unique_ptr<OrbExtractor>> extractors;  // one per image size
  auto worker = [&] {
    for (std::size_t i = next++; i < files.size(); i = next++) {
      const cv::Mat grey = cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE);
      if (grey.empty()) {
        errors[i] = files[i].string() + ": cannot be decoded as an image";
        continue;
      }
      const OrbExtractor* extractor = nullptr;
      {
        std::lock_guard lock(extractors_mutex);
        auto& slot = extractors[{grey.cols, grey.rows}];
        if (!slot) slot = std::make_unique<OrbExtractor>(orb, camera_of_size(grey.size()));
        extractor = slot.get();
      }
      descriptors[i] = extractor->extract(grey).descriptors;
    }
  };
  const int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& thread : pool) thread.join();
  for (const std::string& error : errors) {
    if (!error.empty()) throw Error(error);
  }
  for (cv::Mat& d : descriptors) {
    data.features += static_cast<std::size_t>(d.rows);
    data.descriptors.push_back(std::move(d));
  }
  spdlog::info("{}: {} images", folder.string(), files.size());
}

}  // namespace

std::vector<std::filesystem::path> image_files(const std::filesystem::path& folder) {
  std::error_code error;
  if (!std::filesystem::is_directory(folder, error)) throw Error(folder.string() + ": no such image folder");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.is_regular_file() && is_image_file(entry.path())) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    throw Error(folder.string() + ": no image files in it (.png, .jpg, .jpeg, .bmp, .ppm, .pgm, .tif, .tiff)");
  }
  return files;
}

VocabularyData collect_vocabulary_data(const SlamConfig& config, const VocabularyDataOptions& options) {
  if (options.every == 0) throw Error("every: must be at least 1");
  if (options.datasets.empty() && options.image_folders.empty()) {
    throw Error("no training images: give at least one dataset or image folder");
  }
  VocabularyData data;
  for (const auto& dataset : options.datasets) add_dataset(config, dataset, options, data);
  for (const auto& folder : options.image_folders) add_image_folder(config.orb, folder, options, data);
  return data;
}

}  // namespace sp
