#pragma once
// The descriptors a vocabulary is trained on (stillpoint-vocab train): ORB features as a SLAM run
// extracts them. Dataset frames go through the pipeline's own FramePreparation with the config
// (rectification, the `dynamic` section's masks: no words from people, ORB settings); plain image
// folders are read as grey images and extracted with the config's `orb` section, unmasked.
#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include "system/config.h"

namespace sp {

struct VocabularyDataOptions {
  std::vector<std::filesystem::path> datasets;       // read the way the config says
  std::vector<std::filesystem::path> image_folders;  // every image file in each, by name
  std::size_t every = 1;                             // every Nth frame / image of each source
  std::size_t max_per_source = SIZE_MAX;             // at most this many of each source
  int threads = 0;                                   // image folders: extraction threads (0: all cores)
};

struct VocabularyData {
  std::vector<cv::Mat> descriptors;  // one matrix per image
  std::size_t features = 0;
  std::size_t masked_corners = 0;  // FAST corners the masks removed (dataset frames)
};

// Image files: .png, .jpg, .jpeg, .bmp, .ppm, .pgm, .tif, .tiff (any case), sorted by name.
std::vector<std::filesystem::path> image_files(const std::filesystem::path& folder);

// Throws sp::Error naming the folder or file: no images, an undecodable image, a bad dataset.
VocabularyData collect_vocabulary_data(const SlamConfig& config, const VocabularyDataOptions& options);

}  // namespace sp
