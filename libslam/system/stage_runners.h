#pragma once
// How the pipeline's stages are run: the one place that differs between the two modes.
//
//   sequential: frames are read, prepared, tracked and every keyframe is mapped on the caller's
//               thread, in a fixed order; two runs give byte-identical outputs.
//   threaded:   frames are decoded ahead in a reader thread (bounded queue), and keyframes go to
//               local mapping in its own thread through a bounded, closable queue (local BA yields
//               while a newer keyframe waits), then to loop closing in its own thread the same way
//               (global BA in yet another, system/loop_stage.h).
// In sequential runs each keyframe is mapped and then checked for loops right after tracking made it.
// Frame preparation and tracking run on the caller's thread in both modes (preparation reads the
// pose history tracking writes, and the async masker has its own thread).
#include <exception>
#include <memory>
#include <optional>
#include <thread>
#include <utility>

#include "core/bounded_queue.h"
#include "core/timing.h"
#include "io/frame_source.h"
#include "system/loop_stage.h"
#include "system/mapping_stage.h"

namespace sp {

// Frames in dataset order. A reader error reaches the caller in next().
class FrameFeed {
 public:
  virtual ~FrameFeed() = default;
  virtual std::optional<Frame> next() = 0;
  // Stops reading (then FrameReader::skipped() is final).
  virtual void stop() = 0;
};

// Keyframes to local mapping, then to loop closing.
class MappingRunner {
 public:
  virtual ~MappingRunner() = default;
  // Maps the keyframe now or queues it; rethrows an error of the mapping thread.
  virtual void submit(const KeyframeJob& job) = 0;
  // Keyframes waiting for local mapping.
  virtual std::size_t waiting() const = 0;
  // Maps (and checks for loops) what is still queued, waits for a running global BA, then stops;
  // rethrows an error of these threads.
  virtual void finish() = 0;
};

struct StageRunners {
  std::unique_ptr<FrameFeed> frames;
  std::unique_ptr<MappingRunner> mapping;
};

// Threads record their CPU time in `cpu` when they end (reader, mapping, loop).
StageRunners make_stage_runners(bool threaded, FrameReader& reader, MappingStage& mapping, LoopStage& loop,
                                CpuLedger& cpu);

}  // namespace sp
