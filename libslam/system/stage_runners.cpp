#include "system/stage_runners.h"

#include <functional>
#include <string>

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
  PrefetchingFeed(FrameReader& reader, CpuLedger& cpu) : reader_(reader), cpu_(cpu), queue_(kFramesAhead) {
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
    cpu_.add_this_thread("reader");
  }

  FrameReader& reader_;
  CpuLedger& cpu_;
  BoundedQueue<Frame> queue_;
  std::exception_ptr error_;
  std::thread thread_;
};

class InlineKeyframes final : public MappingRunner {
 public:
  InlineKeyframes(MappingStage& mapping, LoopStage& loop) : mapping_(mapping), loop_(loop) {}
  void submit(const KeyframeJob& job) override {
    mapping_.process(job, nullptr, 0);
    loop_.process(job);
  }
  std::size_t waiting() const override { return 0; }
  void finish() override { loop_.finish(); }

 private:
  MappingStage& mapping_;
  LoopStage& loop_;
};

// A stage in its own thread behind a bounded, closable queue of keyframes; `work` gets each job
// and the queue (to see whether newer jobs wait). An error ends the thread and is rethrown by
// finish() (and by the next push).
class KeyframeWorker {
 public:
  using Work = std::function<void(const KeyframeJob&, const BoundedQueue<KeyframeJob>&)>;
  KeyframeWorker(std::size_t capacity, Work work, std::string name, CpuLedger& cpu)
      : queue_(capacity), work_(std::move(work)), name_(std::move(name)), cpu_(cpu) {
    thread_ = std::thread([this] { run(); });
  }
  ~KeyframeWorker() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
  }
  KeyframeWorker(const KeyframeWorker&) = delete;
  KeyframeWorker& operator=(const KeyframeWorker&) = delete;

  void push(const KeyframeJob& job) {
    if (!queue_.push(job)) finish();  // closed: the thread failed, and finish() rethrows
  }
  std::size_t waiting() const { return queue_.size(); }
  void finish() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  void run() {
    try {
      while (auto job = queue_.pop()) work_(*job, queue_);
    } catch (...) {
      error_ = std::current_exception();
      queue_.close();
    }
    cpu_.add_this_thread(name_);
  }

  BoundedQueue<KeyframeJob> queue_;
  Work work_;
  std::string name_;
  CpuLedger& cpu_;
  std::exception_ptr error_;
  std::thread thread_;
};

// Local mapping and loop closing each in their own thread: a keyframe goes to loop closing once
// local mapping is done with it.
class KeyframeThreads final : public MappingRunner {
 public:
  KeyframeThreads(MappingStage& mapping, LoopStage& loop, CpuLedger& cpu)
      : loop_(loop),
        loop_worker_(
            kKeyframeQueue, [&loop](const KeyframeJob& job, const auto&) { loop.process(job); }, "loop", cpu),
        mapping_worker_(
            kKeyframeQueue,
            [this, &mapping](const KeyframeJob& job, const BoundedQueue<KeyframeJob>& queue) {
              mapping.process(job, &queue.has_waiting(), queue.size());
              loop_worker_.push(job);
            },
            "mapping", cpu) {}

  void submit(const KeyframeJob& job) override { mapping_worker_.push(job); }
  std::size_t waiting() const override { return mapping_worker_.waiting(); }
  // Every stage is stopped even when one failed (a global BA must not outlive the run); the first
  // error is rethrown.
  void finish() override {
    std::exception_ptr error;
    const auto stop = [&error](auto&& step) {
      try {
        step();
      } catch (...) {
        if (!error) error = std::current_exception();
      }
    };
    stop([this] { mapping_worker_.finish(); });  // maps what is queued; then loop closing sees every keyframe
    stop([this] { loop_worker_.finish(); });
    stop([this] { loop_.finish(); });  // a running global BA ends and is applied
    if (error) std::rethrow_exception(error);
  }

 private:
  LoopStage& loop_;
  KeyframeWorker loop_worker_;
  KeyframeWorker mapping_worker_;
};

}  // namespace

StageRunners make_stage_runners(bool threaded, FrameReader& reader, MappingStage& mapping, LoopStage& loop,
                                CpuLedger& cpu) {
  StageRunners runners;
  if (threaded) {
    runners.frames = std::make_unique<PrefetchingFeed>(reader, cpu);
    runners.mapping = std::make_unique<KeyframeThreads>(mapping, loop, cpu);
  } else {
    runners.frames = std::make_unique<ReaderFeed>(reader);
    runners.mapping = std::make_unique<InlineKeyframes>(mapping, loop);
  }
  return runners;
}

}  // namespace sp
