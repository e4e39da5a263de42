#pragma once
// Stage 4 of the pipeline: loop closing of each keyframe after local mapping (loop/). One
// LoopDetector per map of the atlas (its pending candidates belong to that map). A verified loop
// is corrected at once, under the map's exclusive lock (local mapping and tracking wait for that
// short step only). Without a loop, a keyframe that sees a place of another live map merges the
// two (loop.merge; loop/map_merger.h): the other map moves into the keyframe's, under both maps'
// exclusive locks (lower index first) and only if the other map is not the active one (the atlas
// then keeps tracking out of it). Keyframes of a map merged away are not looked at any more.
// After either, global bundle adjustment runs
//   concurrent (threaded runs): in its own thread, while tracking and local mapping go on; a newer
//              loop aborts it and waits for it to stop before correcting;
//   inline (--sequential): right after the correction, on the caller's thread, so a sequential run
//              repeats byte for byte.
#include <atomic>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "core/timing.h"
#include "io/run_record.h"
#include "loop/global_ba.h"
#include "loop/loop_closer.h"
#include "loop/loop_detector.h"
#include "loop/map_merger.h"
#include "system/run_geometry.h"
#include "system/tracking_stage.h"

namespace sp {

class LoopStage {
 public:
  // enabled: loop.enabled and a vocabulary (keyframes have words). cpu: where a global-BA thread
  // records its CPU time (null: not recorded).
  LoopStage(const SlamConfig& config, const RunGeometry& geometry, const std::vector<double>& scales, Atlas& atlas,
            bool enabled, bool concurrent_global_ba, CpuLedger* cpu = nullptr);
  ~LoopStage();
  LoopStage(const LoopStage&) = delete;
  LoopStage& operator=(const LoopStage&) = delete;

  void process(const KeyframeJob& job);
  // Waits for a running global BA (its result is applied); rethrows its error.
  void finish();
  // Only after finish(): one record per loop closed or maps merged (LoopRecord::merge), in order.
  const std::vector<LoopRecord>& records() const { return records_; }
  // Maps are merged (loop closing on, loop.merge).
  bool merging() const { return enabled_ && options_.merge; }

 private:
  LoopDetector& detector(std::size_t map);
  void close_loop(const KeyframeJob& job, const LoopMatch& match, double detect_ms);
  void try_merge(const KeyframeJob& job);
  void merge(const KeyframeJob& job, const LoopMatch& match, double detect_ms);
  static LoopRecord detected_record(const KeyframeJob& job, const LoopMatch& match, double detect_ms);
  std::size_t add_record(const LoopRecord& record);
  void stop_global_ba();
  void start_global_ba(std::size_t map, std::size_t record);
  void run_global_ba(std::size_t map, std::size_t record);

  LoopOptions options_;
  PlaceOptions place_;
  PoseSearch search_;
  LoopCloser closer_;
  MapMerger merger_;
  GlobalBundleAdjuster global_ba_;
  Atlas& atlas_;
  bool enabled_;
  bool concurrent_;
  CpuLedger* cpu_;
  std::vector<std::unique_ptr<LoopDetector>> detectors_;  // per map
  std::vector<LoopRecord> records_;
  std::thread global_ba_thread_;
  std::atomic<bool> abort_global_ba_{false};
  std::mutex records_mutex_;  // the global BA thread writes its record's result
  std::exception_ptr global_ba_error_;
};

}  // namespace sp
