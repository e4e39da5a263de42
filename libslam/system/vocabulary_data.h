#pragma once
// The descriptors a vocabulary is trained on (stillpoint-vocab train): ORB features as a SLAM run
// extracts them, from several sources, each read its own way:
// - a dataset with a run configuration: through the pipeline's own FramePreparation
//   (rectification, the `dynamic` section's masks: no words from people, the `orb` section);
// - a folder of image files: grey images extracted with a configuration's `orb` section, unmasked.
// A sources file (YAML, paths relative to it) lists several, each with its own config, overrides
// and frame step (configs/vocabulary/default_sources.yaml trains the default vocabulary):
//   sources:
//     - {dataset: ../seq, config: ../configs/bonn.yaml, set: {dynamic.enabled: true}, every: 2}
//     - {images: ../photos, every: 1, max_images: 100}
#include <filesystem>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "system/config.h"

namespace sp {

struct VocabularySource {
  std::optional<std::filesystem::path> dataset;  // exactly one of dataset and images
  std::optional<std::filesystem::path> images;
  SlamConfig config;      // the dataset's configuration (images: only its orb section is used)
  std::size_t every = 1;  // every Nth frame / image
  std::size_t max_images = SIZE_MAX;
  std::string name() const;
};

struct VocabularyData {
  std::vector<cv::Mat> descriptors;  // one matrix per image
  std::vector<std::size_t> frames;   // per image: its frame index in its dataset (or position in its folder)
  std::size_t features = 0;
  std::size_t masked_corners = 0;  // FAST corners the masks removed (dataset frames)
};

// Image files: .png, .jpg, .jpeg, .bmp, .ppm, .pgm, .tif, .tiff (any case), sorted by name.
std::vector<std::filesystem::path> image_files(const std::filesystem::path& folder);

// Reads a sources file; throws ConfigError naming the file, entry and key of every problem.
std::vector<VocabularySource> read_vocabulary_sources(const std::filesystem::path& path);

// threads: image-folder extraction threads (0: all cores). Throws sp::Error naming the folder or
// file: no images, an undecodable image, a bad dataset.
VocabularyData collect_vocabulary_data(const std::vector<VocabularySource>& sources, int threads);

}  // namespace sp
