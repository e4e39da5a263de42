#include "system/loop_stage.h"

#include <spdlog/spdlog.h>

#include <mutex>
#include <shared_mutex>

#include "core/stopwatch.h"

namespace sp {

namespace {

void record_match(const LoopMatch& match, LoopRecord& record) {
  record.keyframe = match.keyframe;
  record.candidate = match.candidate;
  record.candidate_frame = match.candidate_frame;
  record.score = match.score;
  record.word_matches = match.word_matches;
  record.ransac_inliers = match.ransac_inliers;
  record.inliers = match.inliers;
  record.confirmations = match.confirmations;
}

void record_correction(const LoopCorrection& correction, LoopRecord& record) {
  record.window = correction.window;
  record.fused = correction.fused;
  record.new_observations = correction.new_observations;
  record.loop_links = correction.loop_links;
  record.graph_keyframes = correction.graph_keyframes;
  record.graph_edges = correction.graph_edges;
  record.translation_m = correction.translation_m;
  record.rotation_deg = correction.rotation_deg;
}

GlobalBaRecord global_ba_record(const GlobalBaReport& report) {
  GlobalBaRecord out;
  out.applied = report.applied;
  out.keyframes = report.keyframes;
  out.points = report.points;
  out.observations = report.observations;
  out.propagated = report.propagated;
  out.iterations = report.solver.iterations;
  out.converged = report.solver.converged;
  out.solve_ms = report.solve_ms;
  out.apply_ms = report.apply_ms;
  return out;
}

}  // namespace

LoopStage::LoopStage(const SlamConfig& config, const RunGeometry& geometry, const std::vector<double>& scales,
                     Atlas& atlas, bool enabled, bool concurrent_global_ba, CpuLedger* cpu)
    : options_(config.loop),
      place_(config.place),
      search_(geometry.model, geometry.camera, scales),
      closer_(config.loop, geometry.camera, scales),
      global_ba_(config.loop, geometry.model, scales),
      atlas_(atlas),
      enabled_(enabled && config.loop.enabled),
      concurrent_(concurrent_global_ba),
      cpu_(cpu) {}

LoopStage::~LoopStage() {
  abort_global_ba_ = true;
  if (global_ba_thread_.joinable()) global_ba_thread_.join();
}

LoopDetector& LoopStage::detector(std::size_t map) {
  while (detectors_.size() <= map) detectors_.push_back(std::make_unique<LoopDetector>(options_, place_, search_));
  return *detectors_[map];
}

void LoopStage::process(const KeyframeJob& job) {
  if (!enabled_) return;
  Map& map = atlas_.map(job.map);
  const Stopwatch detect_time;
  LoopDetection detection;
  {
    std::shared_lock lock(map.mutex());
    detection = detector(job.map).detect(job.keyframe, map);
  }
  if (!detection.loop) return;
  LoopRecord record;
  record.frame = job.frame;
  record.map = job.map;
  record_match(*detection.loop, record);
  record.detect_ms = detect_time.milliseconds();
  stop_global_ba();  // a newer loop supersedes a running global BA
  const Stopwatch correct_time;
  {
    std::unique_lock lock(map.mutex());
    record_correction(closer_.correct(*detection.loop, map), record);
  }
  record.correct_ms = correct_time.milliseconds();
  detector(job.map).closed_at(job.keyframe);
  spdlog::info("loop closed: keyframe {} (frame {}) with keyframe {}, {} inliers, corrected by {:.3f} m / {:.2f} deg",
               record.keyframe, record.frame, record.candidate, record.inliers, record.translation_m,
               record.rotation_deg);
  std::size_t index = 0;
  {
    std::lock_guard lock(records_mutex_);
    index = records_.size();
    records_.push_back(record);
  }
  if (options_.global_ba) start_global_ba(job.map, index);
}

void LoopStage::stop_global_ba() {
  if (!global_ba_thread_.joinable()) return;
  abort_global_ba_ = true;
  global_ba_thread_.join();
  abort_global_ba_ = false;
  if (global_ba_error_) std::rethrow_exception(std::exchange(global_ba_error_, nullptr));
}

void LoopStage::run_global_ba(std::size_t map, std::size_t record) {
  const GlobalBaReport report = global_ba_.run(atlas_.map(map), &abort_global_ba_);
  std::lock_guard lock(records_mutex_);
  records_[record].global_ba = global_ba_record(report);
}

void LoopStage::start_global_ba(std::size_t map, std::size_t record) {
  if (!concurrent_) {
    run_global_ba(map, record);
    return;
  }
  global_ba_thread_ = std::thread([this, map, record] {
    try {
      run_global_ba(map, record);
    } catch (...) {
      global_ba_error_ = std::current_exception();
    }
    if (cpu_) cpu_->add_this_thread("global_ba");
  });
}

void LoopStage::finish() {
  if (global_ba_thread_.joinable()) global_ba_thread_.join();
  if (global_ba_error_) std::rethrow_exception(std::exchange(global_ba_error_, nullptr));
}

}  // namespace sp
