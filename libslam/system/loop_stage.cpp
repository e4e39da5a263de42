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
      merger_(config.loop, geometry.model, geometry.camera, scales),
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
  if (!enabled_ || atlas_.merged_into(job.map)) return;  // a merged map's keyframes moved with it
  Map& map = atlas_.map(job.map);
  const Stopwatch detect_time;
  LoopDetection detection;
  {
    std::shared_lock lock(map.mutex());
    detection = detector(job.map).detect(job.keyframe, map);
  }
  if (detection.loop) {
    close_loop(job, *detection.loop, detect_time.milliseconds());
  } else if (merging() && !detection.pending) {
    try_merge(job);
  }
}

LoopRecord LoopStage::detected_record(const KeyframeJob& job, const LoopMatch& match, double detect_ms) {
  LoopRecord record;
  record.frame = job.frame;
  record.map = job.map;
  record_match(match, record);
  record.detect_ms = detect_ms;
  return record;
}

std::size_t LoopStage::add_record(const LoopRecord& record) {
  std::lock_guard lock(records_mutex_);
  records_.push_back(record);
  return records_.size() - 1;
}

void LoopStage::close_loop(const KeyframeJob& job, const LoopMatch& match, double detect_ms) {
  Map& map = atlas_.map(job.map);
  LoopRecord record = detected_record(job, match, detect_ms);
  stop_global_ba();  // a newer loop supersedes a running global BA
  const Stopwatch correct_time;
  {
    std::unique_lock lock(map.mutex());
    record_correction(closer_.correct(match, map), record);
  }
  record.correct_ms = correct_time.milliseconds();
  detector(job.map).closed_at(job.keyframe);
  spdlog::info("loop closed: keyframe {} (frame {}) with keyframe {}, {} inliers, corrected by {:.3f} m / {:.2f} deg",
               record.keyframe, record.frame, record.candidate, record.inliers, record.translation_m,
               record.rotation_deg);
  const std::size_t index = add_record(record);
  if (options_.global_ba) start_global_ba(job.map, index);
}

void LoopStage::try_merge(const KeyframeJob& job) {
  const Stopwatch detect_time;
  // The keyframe's map and every other live map, shared-locked in index order.
  std::vector<std::shared_lock<std::shared_mutex>> locks;
  std::vector<OtherMap> others;
  for (std::size_t m = 0; m < atlas_.size(); ++m) {
    if (m != job.map && atlas_.merged_into(m)) continue;
    Map& map = atlas_.map(m);
    locks.emplace_back(map.mutex());
    if (m != job.map && !map.keyframes().empty()) others.push_back({m, &map});
  }
  if (others.empty()) return;
  const LoopDetection detection = detector(job.map).detect_merge(job.keyframe, atlas_.map(job.map), others);
  locks.clear();
  spdlog::debug("merge detection for keyframe {} of map {} (frame {}): {} candidates, {} verified{}", job.keyframe,
                job.map, job.frame, detection.candidates, detection.verified, detection.pending ? ", pending" : "");
  if (detection.loop) merge(job, *detection.loop, detect_time.milliseconds());
}

void LoopStage::merge(const KeyframeJob& job, const LoopMatch& match, double detect_ms) {
  const std::size_t from = match.candidate_map;
  if (!atlas_.begin_merge(from, job.map)) {
    spdlog::debug("merge of map {} into map {} skipped: tracking is in map {}", from, job.map, atlas_.active_index());
    return;
  }
  LoopRecord record = detected_record(job, match, detect_ms);
  stop_global_ba();
  const Stopwatch merge_time;
  Map& into = atlas_.map(job.map);
  Map& other = atlas_.map(from);
  MergeReport report;
  {
    std::unique_lock first(from < job.map ? other.mutex() : into.mutex());
    std::unique_lock second(from < job.map ? into.mutex() : other.mutex());
    report = merger_.merge(match, into, other, from < job.map);
  }
  if (!report.merged) {  // local mapping culled the keyframe or the candidate after detection
    atlas_.cancel_merge(from);
    return;
  }
  record.correct_ms = merge_time.milliseconds();
  record_correction(report.weld, record);
  record.merge = MergeDetails{from,
                              report.keyframes_moved,
                              report.points_moved,
                              report.moved_into_other,
                              report.welding_keyframes,
                              report.ba_outliers};
  atlas_.finish_merge({from, job.map, job.frame, report.remap.keyframes});
  detector(job.map).closed_at(job.keyframe);
  spdlog::info("maps merged: map {} ({} keyframes) into map {} at keyframe {} (frame {}), {} inliers", from,
               report.keyframes_moved, job.map, record.keyframe, record.frame, record.inliers);
  const std::size_t index = add_record(record);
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
