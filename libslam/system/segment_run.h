#pragma once
// Masks without SLAM (stillpoint-segment): the `dynamic` section's source run over single images
// or over a dataset exactly as a --sequential SLAM run would see them (same policy, lag,
// propagation and dilation). For offline masks (then `dynamic.source: folder`), for measuring
// mask quality against ground-truth masks, and for timing a model.
//
// Output folder: masks/<image stem>.png (255 = dynamic, image size; stereo: the rectified left
// image) and segmentation.json (per frame: which frame's segmentation the mask comes from, times,
// instances), with --dump-outputs also raw/<image stem>.<output name>.npy (float32, the network's
// outputs for that image). It is written under <out>.partial and renamed when complete.
#include <filesystem>
#include <vector>

#include "system/config.h"

namespace sp {

struct SegmentRunOptions {
  std::filesystem::path out;
  std::vector<std::filesystem::path> images;  // single images (each segmented on its own); else the dataset
  std::filesystem::path dataset;
  std::size_t max_frames = SIZE_MAX;
  int repeat = 1;             // segment each single image this many times (the median time is reported)
  bool dump_outputs = false;  // single images, YOLO source: the raw network outputs as <stem>.<output>.npy
};

struct SegmentRunSummary {
  std::size_t frames = 0;
  std::size_t segmentations = 0;
  double median_segment_ms = 0.0;
};

SegmentRunSummary run_segmentation(const SlamConfig& config, const SegmentRunOptions& options);

}  // namespace sp
