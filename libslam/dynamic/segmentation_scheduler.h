#pragma once
// When a frame's segmentation becomes available to tracking.
//
// Both schedulers behave like one segmentation worker that is either busy or free: offer() hands
// it the newest frame (a frame offered while it is busy replaces any frame still waiting, so the
// worker always starts on the newest frame), take() returns the newest finished segmentation not
// taken yet, without waiting. The first offered frame is the exception: take() waits for its
// segmentation, so that tracking never initialises a map on unmasked people (a one-time start-up
// cost, like a camera's warm-up). keep(frame) asks that a frame still waiting is not replaced by
// newer ones: tracking made a keyframe of it, and its own late segmentation cleans the map
// (Map::mark_dynamic).
//   - ThreadedScheduler: the worker is a thread (the async policy of a threaded run). Tracking
//     never waits after the first frame; nothing polls (condition variables).
//   - LaggedScheduler: the segmentation is computed in the caller's thread, but released only
//     `lag_frames` frames after the frame it belongs to, and the worker counts as busy until then.
//     lag 0 is the sync policy (each frame gets its own mask); lag L > 0 is the async policy of a
//     --sequential run, a deterministic stand-in for a worker that takes L frame periods.
// Both take an interval (dynamic.segment_interval_frames): after the start-up frame, a free worker
// starts a frame only when it is at least `interval` frames after the last frame it started (the
// first run after start-up starts at once), so that segmentation leaves the cores to tracking and
// mapping between its runs (mask propagation carries the masks in between); a kept frame (a
// keyframe) is started as soon as the worker is free. Interval 1: it starts whenever it is free.
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "dynamic/mask_source.h"

namespace sp {

// A finished segmentation and the frame it belongs to.
struct FrameSegmentation {
  std::size_t frame = 0;
  Segmentation segmentation;
  cv::Mat grey;  // that frame's grey image (mask propagation tracks from it)
};

class SegmentationScheduler {
 public:
  virtual ~SegmentationScheduler() = default;
  virtual void offer(const FrameImage& frame) = 0;
  // The waiting frame `frame` (if it is the one waiting) is segmented before any newer frame.
  virtual void keep(std::size_t frame) = 0;
  // Rethrows an error of the source (e.g. a missing mask file) on the caller's thread.
  virtual std::optional<FrameSegmentation> take() = 0;
};

class LaggedScheduler final : public SegmentationScheduler {
 public:
  LaggedScheduler(MaskSourceBase& source, std::size_t lag_frames, std::size_t interval_frames = 1);
  void offer(const FrameImage& frame) override;
  void keep(std::size_t frame) override;
  std::optional<FrameSegmentation> take() override;

 private:
  MaskSourceBase& source_;
  std::size_t lag_frames_;
  std::size_t interval_frames_;
  std::size_t starts_ = 0;             // frames the worker started on
  std::size_t last_start_ = 0;         // the frame it last started on
  std::optional<FrameImage> waiting_;  // offered while busy
  bool keep_waiting_ = false;
  std::size_t release_at_ = 0;              // frame at which `busy_` is released
  std::optional<FrameSegmentation> busy_;   // computed, not yet released
  std::optional<FrameSegmentation> ready_;  // released, not yet taken
};

class ThreadedScheduler final : public SegmentationScheduler {
 public:
  explicit ThreadedScheduler(MaskSourceBase& source, std::size_t interval_frames = 1);
  ~ThreadedScheduler() override;  // stops the worker after its current frame
  ThreadedScheduler(const ThreadedScheduler&) = delete;
  ThreadedScheduler& operator=(const ThreadedScheduler&) = delete;
  void offer(const FrameImage& frame) override;
  void keep(std::size_t frame) override;
  std::optional<FrameSegmentation> take() override;

 private:
  void work();
  bool may_start() const;  // under mutex_

  MaskSourceBase& source_;
  std::size_t interval_frames_;
  std::mutex mutex_;
  std::condition_variable wake_worker_, result_ready_;
  std::optional<FrameImage> waiting_;
  bool keep_waiting_ = false;
  std::optional<FrameSegmentation> ready_;
  std::exception_ptr error_;
  bool first_taken_ = false;
  std::size_t starts_ = 0;
  std::size_t last_start_ = 0;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace sp
