#pragma once
// Opens a dataset the way a run will, validates every frame, and summarises it (--dry-run).
#include <filesystem>
#include <string>
#include <vector>

#include "io/dataset_index.h"
#include "io/frame_source.h"
#include "system/config.h"

namespace sp {

struct DatasetSummary {
  std::string layout;
  std::filesystem::path root;
  SensorType sensor = SensorType::Rgbd;
  std::size_t frames = 0;          // frames in the index (after indexing problems were dropped)
  std::size_t unpaired = 0;        // TUM: colour frames left out for want of a depth partner
  std::size_t frames_checked = 0;  // frames decoded and validated
  std::size_t frames_bad = 0;      // frames that failed validation (skip policy)
  double duration_seconds = 0.0;
  int width = 0;
  int height = 0;
  bool has_groundtruth = false;
  std::string groundtruth;            // path, or why there is none
  std::vector<std::string> problems;  // index and frame problems (skip policy)
  // Stereo: the geometry every frame is brought into (after rectification of raw pairs).
  bool rectifies = false;
  double rectified_fx = 0.0;
  double baseline = 0.0;
};

struct DatasetCheckOptions {
  std::filesystem::path association_file;  // TUM only; empty: associate by time
  FrameSelection frames;
};

// Indexes a dataset the way the config says and checks that its sensor is the camera's; the one
// place where a run and a dry run open a dataset. Throws DatasetError / ConfigError.
DatasetIndex open_dataset(const SlamConfig& config, const std::filesystem::path& root,
                          const std::filesystem::path& association_file);

// One line when the dataset's median frame rate differs from camera.fps by more than 20 % (the
// config's nominal rate is then not what the run sees), empty otherwise.
std::string describe_frame_rate(const DatasetIndex& index, double fps);

// Throws DatasetError / ConfigError (stop policy: on the first bad frame) with a clear message,
// including a camera type that does not match the dataset's sensor.
DatasetSummary check_dataset(const SlamConfig& config, const std::filesystem::path& root,
                             const DatasetCheckOptions& options);

std::string format_summary(const DatasetSummary& summary);

// What a run would mask, for --dry-run: source, model, input size, classes, policy, dilation.
// Loads the model (YOLO) or checks the folder exactly as a run does, so a model that does not
// load fails here with the run's message. "masking: off ..." when dynamic.enabled is false.
std::string describe_masking(const DynamicOptions& options);

// The `place` section as a dry run reports it: off, or the vocabulary (loaded: words, k, L, the
// checksum and how long the load took). Throws the run's error when the vocabulary does not load.
std::string describe_place(const PlaceOptions& options);

// The `loop` section as a dry run reports it: on (global BA, the drift check), or off and why
// (loop.enabled: false, or no vocabulary to detect loops with).
std::string describe_loop(const LoopOptions& loop, const PlaceOptions& place);

}  // namespace sp
