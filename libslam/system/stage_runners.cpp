#include "system/stage_runners.h"

namespace sp {

namespace {

constexpr std::size_t kFramesAhead = 3;    // decoded frames waiting at most (threaded)
constexpr std::size_t kKeyframeQueue = 8;  // keyframes waiting for local mapping at most (threaded)

class ReaderFeed final : public FrameFeed {
 public:
  explicit ReaderFeed(FrameReader& reader) : reader_(reader) {}
  std::optional<Frame> next() override { return reader_.next(); }
  void stop() override {}

 private:
  FrameReader& reader_;
};

// Decodes ahead in its own thread: image and depth PNG decoding is ~40 % of a frame's work in the
// tracking thread otherwise.
class PrefetchingFeed final : public FrameFeed {
 public:
  explicit PrefetchingFeed(FrameReader& reader) : reader_(reader), queue_(kFramesAhead) {
    thread_ = std::thread([this] { read(); });
  }
  ~PrefetchingFeed() override { stop(); }
  PrefetchingFeed(const PrefetchingFeed&) = delete;
  PrefetchingFeed& operator=(const PrefetchingFeed&) = delete;

  std::optional<Frame> next() override {
    std::optional<Frame> frame = queue_.pop();
    if (!frame) {
      stop();
      if (error_) std::rethrow_exception(error_);
    }
    return frame;
  }
  void stop() override {
    queue_.close();
    if (thread_.joinable()) thread_.join();
  }

 private:
  void read() {
    try {
      while (auto frame = reader_.next()) {
        if (!queue_.push(std::move(*frame))) return;  // the consumer stopped early
      }
    } catch (...) {
      error_ = std::current_exception();
    }
    queue_.close();
  }

  FrameReader& reader_;
  BoundedQueue<Frame> queue_;
  std::exception_ptr error_;
  std::thread thread_;
};

class InlineMapping final : public MappingRunner {
 public:
  explicit InlineMapping(MappingStage& stage) : stage_(stage) {}
  void submit(const KeyframeJob& job) override { stage_.process(job, nullptr, 0); }
  std::size_t waiting() const override { return 0; }
  void finish() override {}

 private:
  MappingStage& stage_;
};

class MappingThread final : public MappingRunner {
 public:
  explicit MappingThread(MappingStage& stage) : stage_(stage), queue_(kKeyframeQueue) {
    thread_ = std::thread([this] { work(); });
  }
  ~MappingThread() override {
    queue_.close();
    if (thread_.joinable()) thread_.join();
  }
  MappingThread(const MappingThread&) = delete;
  MappingThread& operator=(const MappingThread&) = delete;

  void submit(const KeyframeJob& job) override {
    if (!queue_.push(job)) finish();  // closed: the mapping thread failed, and finish() rethrows
  }
  std::size_t waiting() const override { return queue_.size(); }
  void finish() override {
    queue_.close();
    if (thread_.joinable()) thread_.join();
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  void work() {
    try {
      while (auto job = queue_.pop()) stage_.process(*job, &queue_.has_waiting(), queue_.size());
    } catch (...) {
      error_ = std::current_exception();
      queue_.close();
    }
  }

  MappingStage& stage_;
  BoundedQueue<KeyframeJob> queue_;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace

StageRunners make_stage_runners(bool threaded, FrameReader& reader, MappingStage& mapping) {
  StageRunners runners;
  if (threaded) {
    runners.frames = std::make_unique<PrefetchingFeed>(reader);
    runners.mapping = std::make_unique<MappingThread>(mapping);
  } else {
    runners.frames = std::make_unique<ReaderFeed>(reader);
    runners.mapping = std::make_unique<InlineMapping>(mapping);
  }
  return runners;
}

}  // namespace sp
