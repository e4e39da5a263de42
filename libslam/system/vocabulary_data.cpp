#include "system/vocabulary_data.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <thread>

#include "core/error.h"
#include "dynamic/pose_history.h"
#include "io/yaml_options.h"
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

void add_dataset(const VocabularySource& source_entry, VocabularyData& data) {
  const std::filesystem::path& dataset = *source_entry.dataset;
  SlamConfig sync = source_entry.config;
  sync.dynamic.policy = MaskPolicy::Sync;  // every training frame with its own mask
  const FrameSource source(open_dataset(sync, dataset, {}), cv::Size(sync.camera.width, sync.camera.height));
  FrameReader reader(source, sync.dataset.on_bad_frame, {0, source_entry.max_images, source_entry.every});
  const RunGeometry geometry = make_run_geometry(sync);
  const OrbExtractor extractor(sync.orb, geometry.camera);
  const std::unique_ptr<DynamicMasker> masker = make_dynamic_masker(sync.dynamic, false);
  const PoseHistory poses(geometry.camera.intrinsics());
  const FramePreparation preparation(sync, geometry, extractor, source, masker.get(), poses, {});
  std::size_t frames = 0;
  while (const auto frame = reader.next()) {
    const PreparedFrame prepared = preparation.process(*frame);
    data.descriptors.push_back(prepared.tracking.features.descriptors.clone());
    data.frames.push_back(frame->index);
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

void add_image_folder(const VocabularySource& source, int threads_wanted, VocabularyData& data) {
  const std::filesystem::path& folder = *source.images;
  const OrbOptions& orb = source.config.orb;
  const std::vector<std::filesystem::path> all = image_files(folder);
  std::vector<std::filesystem::path> files;
  for (std::size_t i = 0; i < all.size() && files.size() < source.max_images; i += source.every) {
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
  const int threads = threads_wanted > 0 ? threads_wanted : static_cast<int>(std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& thread : pool) thread.join();
  for (const std::string& error : errors) {
    if (!error.empty()) throw Error(error);
  }
  for (std::size_t i = 0; i < descriptors.size(); ++i) {
    data.features += static_cast<std::size_t>(descriptors[i].rows);
    data.descriptors.push_back(std::move(descriptors[i]));
    data.frames.push_back(i * source.every);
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

VocabularyData collect_vocabulary_data(const std::vector<VocabularySource>& sources, int threads) {
  if (sources.empty()) throw Error("no training images: give at least one dataset or image folder");
  VocabularyData data;
  for (const VocabularySource& source : sources) {
    if (source.every == 0) throw Error(source.name() + ": every must be at least 1");
    if (source.dataset) {
      add_dataset(source, data);
    } else {
      add_image_folder(source, threads, data);
    }
  }
  return data;
}

std::string VocabularySource::name() const { return (dataset ? *dataset : images.value_or("?")).string(); }

std::vector<VocabularySource> read_vocabulary_sources(const std::filesystem::path& path) {
  const YAML::Node root = load_yaml_file(path);
  const std::filesystem::path base = path.parent_path();
  const auto fail = [&](const std::string& where, const std::string& problem) {
    throw ConfigError(path.string() + ": " + where + ": " + problem);
  };
  if (!root.IsMap() || !root["sources"] || !root["sources"].IsSequence() || root["sources"].size() == 0) {
    fail("sources", "expected a list of sources (each with dataset + config, or images)");
  }
  for (const auto& key : root) {
    if (key.first.as<std::string>() != "sources") fail(key.first.as<std::string>(), "unknown key (expected: sources)");
  }
  static const std::set<std::string> known{"dataset", "config", "set", "images", "every", "max_images"};
  std::vector<VocabularySource> sources;
  for (std::size_t i = 0; i < root["sources"].size(); ++i) {
    const YAML::Node entry = root["sources"][i];
    const std::string where = "sources[" + std::to_string(i) + "]";
    if (!entry.IsMap()) fail(where, "expected a mapping");
    for (const auto& key : entry) {
      if (!known.count(key.first.as<std::string>())) {
        fail(where + "." + key.first.as<std::string>(),
             "unknown key (expected: dataset, config, set, images, every, max_images)");
      }
    }
    if (entry["dataset"].IsDefined() == entry["images"].IsDefined())
      fail(where, "expected exactly one of dataset and images");
    VocabularySource source;
    std::vector<std::string> overrides;
    if (const YAML::Node set = entry["set"]) {
      if (!set.IsMap()) fail(where + ".set", "expected a mapping of KEY: VALUE overrides");
      for (const auto& item : set)
        overrides.push_back(item.first.as<std::string>() + "=" + item.second.as<std::string>());
    }
    if (const YAML::Node config = entry["config"]) {
      source.config = load_config(base / config.as<std::string>(), overrides, base.empty() ? "." : base);
    } else if (entry["dataset"]) {
      fail(where, "a dataset needs a config (how it is read, its camera and its masks)");
    } else if (!overrides.empty()) {
      fail(where + ".set", "overrides need a config");
    }
    if (entry["dataset"]) source.dataset = base / entry["dataset"].as<std::string>();
    if (entry["images"]) source.images = base / entry["images"].as<std::string>();
    for (const char* key : {"every", "max_images"}) {
      if (!entry[key]) continue;
      long long value = 0;
      try {
        value = entry[key].as<long long>();
      } catch (const YAML::Exception&) {
        value = 0;
      }
      if (value < 1)
        fail(where + "." + key, "expected a whole number >= 1, got '" + entry[key].as<std::string>() + "'");
      (std::string(key) == "every" ? source.every : source.max_images) = static_cast<std::size_t>(value);
    }
    sources.push_back(std::move(source));
  }
  return sources;
}

}  // namespace sp
