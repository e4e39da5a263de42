#pragma once
// The SLAM pipeline over a dataset: reader -> features and depth -> tracking -> local mapping,
// and the outputs (docs/formats.md).
//
// Threaded mode: tracking runs in the caller's thread and local mapping in its own, joined by a
// bounded closable queue of keyframe ids; the map is shared through its mutex (short copies and
// write-backs only). Sequential mode (--sequential) runs the same stages in a fixed order on one
// thread: every keyframe is mapped before the next frame is tracked, and two runs give
// byte-identical outputs. --realtime paces the frames by their timestamps (a frame that comes while
// tracking is still busy waits; none is dropped), so an async segmentation lags by as many frames
// as it would behind a live camera.
#include <filesystem>
#include <string>

#include "system/config.h"

namespace sp {

struct RunOptions {
  std::filesystem::path out;
  std::filesystem::path association_file;
  bool sequential = false;
  bool realtime = false;
  bool save_masks = false;  // write each frame's exclusion mask to <out>/masks/<image stem>.png  // deliver frames at the pace of their timestamps, like a live camera
  std::size_t start_frame = 0;
  std::size_t max_frames = SIZE_MAX;
  bool progress = true;  // a progress line on stderr
  std::string version = "unknown";
  std::string config_text;  // the resolved configuration, recorded in run.json
};

struct RunSummary {
  std::size_t frames = 0;
  std::size_t tracked = 0;
  std::size_t keyframes = 0;
  std::size_t points = 0;
  std::size_t maps = 0;
  std::size_t losses = 0;
  std::size_t skipped_frames = 0;
  double seconds = 0.0;
};

RunSummary run_slam(const SlamConfig& config, const std::filesystem::path& dataset, const RunOptions& options);

}  // namespace sp
