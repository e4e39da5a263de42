#pragma once
// A SLAM run over a dataset (docs/architecture.md): the pipeline of stages
//
//   FrameFeed ──Frame──▶ FramePreparation ──PreparedFrame──▶ TrackingStage ──KeyframeJob──▶ MappingStage
//   (read, decode)       (rectify, mask, extract, depth)     (pose, keyframes)              (local mapping)
//
// over one Atlas, and its outputs (trajectories, run.json, map.ply; docs/formats.md). How the
// stages are run, on one thread in a fixed order (--sequential: byte-identical outputs run after
// run) or with the reader and local mapping in their own threads, is decided in one place
// (system/stage_runners.h). --realtime paces the frames by their timestamps (a frame that comes
// while tracking is still busy waits; none is dropped), so an async segmentation lags by as many
// frames as it would behind a live camera.
//
// Outputs are written on every exit path that has something to write: a run that fails or is
// interrupted part-way still writes what it tracked, marked `complete: false` with the reason in
// run.json, and the error is then rethrown.
#include <atomic>
#include <filesystem>
#include <string>

#include "io/frame_source.h"
#include "system/config.h"

namespace sp {

struct RunOptions {
  std::filesystem::path out;
  std::filesystem::path association_file;
  bool sequential = false;
  bool realtime = false;           // deliver frames at the pace of their timestamps, like a live camera
  bool save_masks = false;         // write each frame's exclusion mask to <out>/masks/<image stem>.png
  bool save_features = false;      // write each frame's keypoints and tracked points to <out>/features.jsonl
  std::filesystem::path stream;    // send each frame's record to this Unix datagram socket (io/frame_stream.h)
  FrameSelection frames;           // which frames of the dataset are read (start, count, stride)
  std::filesystem::path load_map;  // start from this atlas file (map/map_file.h)
  std::filesystem::path save_map;  // write the atlas here at the end (also of a run that stopped early)
  bool localize = false;           // with load_map: track and relocalise only, add no keyframe or point
  bool progress = true;            // a progress line (info log) every few frames
  std::string version = "unknown";
  std::string commit = "unknown";  // the source commit of the binary (run.json)
  std::string config_text;         // the resolved configuration, recorded in run.json
  // Raised (e.g. by a SIGINT handler) to end the run after the current frame; outputs are written
  // and marked incomplete. May be null.
  const std::atomic<bool>* interrupt = nullptr;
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
  bool complete = true;  // false: interrupted (see reason); a failed run throws instead
  std::string reason;
};

// Throws Error (and subclasses) for bad input; writes the outputs first when frames were processed.
RunSummary run_slam(const SlamConfig& config, const std::filesystem::path& dataset, const RunOptions& options);

}  // namespace sp
