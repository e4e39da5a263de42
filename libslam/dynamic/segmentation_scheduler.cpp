#include "dynamic/segmentation_scheduler.h"

#include <algorithm>

#include "feature/grey_image.h"

namespace sp {

namespace {
FrameSegmentation segment_frame(MaskSourceBase& source, const FrameImage& frame) {
  return FrameSegmentation{frame.index, source.segment(frame),
                           frame.grey.empty() ? grey_image(frame.image) : frame.grey};
}

// A free worker may start on `candidate`: the start-up frame and the one after it (the interval
// counts between the worker's own runs: the start-up frame is waited for, so an interval no longer
// than the worker's time changes nothing), a kept one, or one the interval allows.
bool interval_allows(std::size_t starts, bool kept, std::size_t last_start, std::size_t interval,
                     std::size_t candidate) {
  return starts < 2 || kept || candidate >= last_start + interval;
}
}  // namespace

LaggedScheduler::LaggedScheduler(MaskSourceBase& source, std::size_t lag_frames, std::size_t interval_frames)
    : source_(source), lag_frames_(lag_frames), interval_frames_(std::max<std::size_t>(interval_frames, 1)) {}

void LaggedScheduler::offer(const FrameImage& frame) {
  if (busy_ && frame.index >= release_at_) {
    ready_ = std::move(busy_);
    busy_.reset();
  }
  if (busy_) {
    if (!keep_waiting_) waiting_ = frame;
    return;
  }
  // The worker is free now: it starts on a kept frame, else on this (the newest) one, once the
  // interval allows.
  const bool kept = keep_waiting_ && waiting_;
  if (!interval_allows(starts_, kept, last_start_, interval_frames_, frame.index)) {
    waiting_ = frame;
    return;
  }
  const FrameImage& start = kept ? *waiting_ : frame;
  last_start_ = start.index;
  ++starts_;
  busy_ = segment_frame(source_, start);
  release_at_ = starts_ > 1 ? frame.index + lag_frames_ : frame.index;  // the first frame's is there at once
  waiting_.reset();
  keep_waiting_ = false;
  if (frame.index >= release_at_) {
    ready_ = std::move(busy_);
    busy_.reset();
  }
}

void LaggedScheduler::keep(std::size_t frame) {
  if (waiting_ && waiting_->index == frame) keep_waiting_ = true;
}

std::optional<FrameSegmentation> LaggedScheduler::take() {
  std::optional<FrameSegmentation> out = std::move(ready_);
  ready_.reset();
  return out;
}

ThreadedScheduler::ThreadedScheduler(MaskSourceBase& source, std::size_t interval_frames)
    : source_(source), interval_frames_(std::max<std::size_t>(interval_frames, 1)), worker_([this] { work(); }) {}

ThreadedScheduler::~ThreadedScheduler() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_worker_.notify_one();
  worker_.join();
}

void ThreadedScheduler::offer(const FrameImage& frame) {
  {
    std::lock_guard lock(mutex_);
    if (!keep_waiting_ || !waiting_) waiting_ = frame;  // replaces an older frame the worker has not started on
  }
  wake_worker_.notify_one();
}

void ThreadedScheduler::keep(std::size_t frame) {
  {
    std::lock_guard lock(mutex_);
    if (waiting_ && waiting_->index == frame) keep_waiting_ = true;
  }
  wake_worker_.notify_one();  // a kept frame may start before the interval is over
}

bool ThreadedScheduler::may_start() const {
  return waiting_.has_value() &&
         interval_allows(starts_, keep_waiting_, last_start_, interval_frames_, waiting_->index);
}

std::optional<FrameSegmentation> ThreadedScheduler::take() {
  std::unique_lock lock(mutex_);
  if (!first_taken_) result_ready_.wait(lock, [&] { return ready_.has_value() || error_ != nullptr; });
  if (error_) std::rethrow_exception(error_);
  std::optional<FrameSegmentation> out = std::move(ready_);
  ready_.reset();
  if (out) first_taken_ = true;
  return out;
}

void ThreadedScheduler::work() {
  std::unique_lock lock(mutex_);
  while (true) {
    wake_worker_.wait(lock, [&] { return stop_ || may_start(); });
    if (stop_) return;
    const FrameImage frame = std::move(*waiting_);
    waiting_.reset();
    keep_waiting_ = false;
    ++starts_;
    last_start_ = frame.index;
    lock.unlock();
    std::optional<FrameSegmentation> result;
    std::exception_ptr error;
    try {
      result = segment_frame(source_, frame);
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    if (error) {
      error_ = error;
      result_ready_.notify_all();
      return;
    }
    ready_ = std::move(result);  // a result nobody took yet is replaced by the newer one
    result_ready_.notify_all();
  }
}

}  // namespace sp
