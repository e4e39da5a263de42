#include "system/slam_system.h"

#include <spdlog/spdlog.h>

#include <unistd.h>
#include <chrono>
#include <fstream>
#include <optional>
#include <shared_mutex>
#include <thread>

#include "core/error.h"
#include "core/stopwatch.h"
#include "core/timing.h"
#include "io/feature_log.h"
#include "io/frame_stream.h"
#include "io/run_record.h"
#include "map/map_file.h"
#include "place/vocabulary_io.h"
#include "system/dataset_check.h"
#include "system/frame_preparation.h"
#include "system/loop_stage.h"
#include "system/mapping_stage.h"
#include "system/run_outputs.h"
#include "system/stage_runners.h"
#include "system/tracking_stage.h"

namespace sp {

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kProgressEvery = 30;  // frames between progress lines

std::optional<Vocabulary> load_place_vocabulary(const PlaceOptions& place) {
  if (place.vocabulary.empty()) {
    spdlog::warn(
        "place.vocabulary is empty: no relocalisation (a lost frame can only re-match its reference "
        "keyframe); the configs in configs/ name configs/vocabulary/stillpoint_k10L4.spvoc");
    return std::nullopt;
  }
  const Stopwatch time;
  Vocabulary vocabulary = load_vocabulary(place.vocabulary.value);
  spdlog::info("vocabulary {}: {} words (k {}, L {}), loaded in {:.0f} ms", place.vocabulary.value.string(),
               vocabulary.word_count(), vocabulary.branching(), vocabulary.levels(), time.milliseconds());
  return vocabulary;
}

// Resident set size of this process [MB] from /proc/self/statm (0 where it is not available).
double resident_mb() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return 0.0;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

std::string error_message(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown error";
  }
}

// --realtime: holds each frame until its timestamp's offset from the first frame has passed.
class Pacer {
 public:
  explicit Pacer(bool enabled) : enabled_(enabled), start_(Clock::now()) {}
  void wait_for(const Timestamp& stamp) {
    if (!enabled_) return;
    if (!started_) first_ns_ = stamp.ns;
    started_ = true;
    std::this_thread::sleep_until(start_ + std::chrono::nanoseconds(stamp.ns - first_ns_));
  }

 private:
  bool enabled_;
  Clock::time_point start_;
  bool started_ = false;
  std::int64_t first_ns_ = 0;
};

// The stages of one run over one atlas, built from the config (see slam_system.h).
class SlamPipeline {
 public:
  SlamPipeline(const SlamConfig& config, const std::filesystem::path& dataset, const RunOptions& options)
      : options_(options),
        source_(open_dataset(config, dataset, options.association_file),
                cv::Size(config.camera.width, config.camera.height)),
        reader_(source_, config.dataset.on_bad_frame, options.frames),
        geometry_(make_run_geometry(config)),
        extractor_(config.orb, geometry_.camera),
        masker_(make_dynamic_masker(config.dynamic, !options.sequential)),
        poses_(geometry_.camera.intrinsics()),
        preparation_(config, geometry_, extractor_, source_, masker_.get(), poses_,
                     options.save_masks ? options.out / "masks" : std::filesystem::path()),
        vocabulary_(load_place_vocabulary(config.place)),
        tracking_(config, geometry_, extractor_.scales(), vocabulary_ ? &*vocabulary_ : nullptr, atlas_, poses_,
                  masker_.get()),
        mapping_(config.mapping, geometry_, extractor_.scales(), atlas_),
        loop_(config, geometry_, extractor_.scales(), atlas_, vocabulary_.has_value() && !options.localize,
              !options.sequential, &cpu_) {
    if (config.loop.enabled && !vocabulary_) spdlog::warn("loop.enabled needs place.vocabulary: no loop closing");
    tracking_.try_other_maps_while_tracking(!loop_.merging());
    if (options.localize && options.load_map.empty())
      throw Error("--localize needs --load-map (the map to localise in)");
    if (!options.load_map.empty()) {
      const Stopwatch time;
      load_atlas(options.load_map, map_context(), atlas_);
      tracking_.start_in_loaded_maps(options.localize);
      spdlog::info("map {}: {} maps, {} keyframes, loaded in {:.0f} ms{}", options.load_map.string(), atlas_.size(),
                   atlas_.maps()[atlas_.active_index()].keyframes().size(), time.milliseconds(),
                   options.localize ? " (localisation only)" : "");
    }
  }

  RunSummary run();

  // --save-map, with what it wrote and how long that took in the log.
  void save_map() const {
    const Stopwatch time;
    save_atlas(atlas_, map_context(), options_.save_map);
    std::size_t keyframes = 0;
    std::size_t points = 0;
    for (const Map& map : atlas_.maps()) {
      keyframes += map.keyframes().size();
      points += map.points().size();
    }
    constexpr double kBytesPerMegabyte = 1e6;
    spdlog::info("map saved to {}: {} maps, {} keyframes, {} points, {:.1f} MB in {:.0f} ms",
                 options_.save_map.string(), atlas_.size(), keyframes, points,
                 static_cast<double>(std::filesystem::file_size(options_.save_map)) / kBytesPerMegabyte,
                 time.milliseconds());
  }

 private:
  void run_frames(StageRunners& runners);
  void process(const Frame& frame, MappingRunner& mapping);
  void open_view_outputs();
  bool interrupted() const { return options_.interrupt && options_.interrupt->load(); }
  void progress_line() const;
  RunSummary summarise() const;
  RunRecord record(const RunSummary& summary) const;
  MapContext map_context() const;

  const RunOptions& options_;
  CpuLedger cpu_;  // per-thread CPU seconds, added by each thread as it ends
  const FrameSource source_;
  FrameReader reader_;
  const RunGeometry geometry_;
  const OrbExtractor extractor_;
  const std::unique_ptr<DynamicMasker> masker_;
  Atlas atlas_;
  PoseHistory poses_;
  FramePreparation preparation_;
  const std::optional<Vocabulary> vocabulary_;
  TrackingStage tracking_;
  MappingStage mapping_;
  LoopStage loop_;
  std::optional<FeatureLog> features_;  // --save-features
  std::optional<FrameStream> stream_;   // --stream
  std::vector<FrameRecord> records_;
  Stopwatch started_;
  std::string stop_reason_;  // why the run ended early; empty when it ran to the end
};

void SlamPipeline::process(const Frame& frame, MappingRunner& mapping) {
  const Stopwatch time;
  const double cpu_start = thread_cpu_ms();
  TrackedFrame tracked = tracking_.process(preparation_.process(frame), mapping.waiting());
  FrameRecord& record = tracked.record;
  record.cpu_ms = thread_cpu_ms() - cpu_start;
  if (tracked.keyframe) {
    const Stopwatch handover;
    mapping.submit(*tracked.keyframe);
    record.map_ms = handover.milliseconds();
  }
  record.total_ms = time.milliseconds();
  record.rss_mb = resident_mb();
  records_.push_back(std::move(record));
  if (tracked.view && features_) features_->write(*tracked.view);
  if (tracked.view && stream_) stream_->send(*tracked.view);
}

// The per-frame views' outputs. features.jsonl goes in the output folder, once it exists; without
// --save-features an older run's file is removed, so the folder never pairs this run's trajectory
// with another run's features.
void SlamPipeline::open_view_outputs() {
  const std::filesystem::path file = options_.out / "features.jsonl";
  if (options_.save_features) {
    features_.emplace(file);
  } else if (std::error_code error; std::filesystem::remove(file, error)) {
    spdlog::info("{}: removed (an earlier run's; this one runs without --save-features)", file.string());
  }
  if (!options_.stream.empty()) {
    const PinholeOptions& k = geometry_.camera.intrinsics();
    stream_.emplace(options_.stream,
                    StreamCamera{geometry_.camera.width(), geometry_.camera.height(), k.fx, k.fy, k.cx, k.cy});
    spdlog::info("streaming frames to {} (never waits for the receiver: records it cannot take are dropped)",
                 options_.stream.string());
  }
  if (features_ || stream_) tracking_.keep_views(stream_.has_value());
}

void SlamPipeline::progress_line() const {
  const Map& map = atlas_.maps().back();
  std::shared_lock lock(map.mutex());
  spdlog::info("frame {}/{}  {:.1f} fps  {}  map {}: {} keyframes, {} points", records_.size(), source_.size(),
               records_.size() / started_.seconds(), records_.back().state, atlas_.size() - 1, map.keyframes().size(),
               map.points().size());
}

void SlamPipeline::run_frames(StageRunners& runners) {
  Pacer pacer(options_.realtime);
  while (auto frame = runners.frames->next()) {
    if (interrupted()) {
      stop_reason_ = "interrupted (SIGINT) before frame " + std::to_string(frame->index);
      return;
    }
    pacer.wait_for(frame->stamp);
    process(*frame, *runners.mapping);
    if (options_.progress && records_.size() % kProgressEvery == 0) progress_line();
  }
}

RunSummary SlamPipeline::summarise() const {
  RunSummary summary;
  summary.frames = records_.size();
  summary.tracked = tracking_.tracked();
  summary.losses = tracking_.losses();
  summary.skipped_frames = reader_.skipped().size();
  summary.maps = atlas_.live_maps();
  for (const Map& map : atlas_.maps()) {
    summary.keyframes += map.keyframes().size();
    summary.points += map.points().size();
  }
  summary.seconds = started_.seconds();
  summary.complete = stop_reason_.empty();
  summary.reason = stop_reason_;
  return summary;
}

MapContext SlamPipeline::map_context() const {
  const PinholeOptions& k = geometry_.camera.intrinsics();
  return {vocabulary_ ? vocabulary_->checksum() : 0,
          k.fx,
          k.fy,
          k.cx,
          k.cy,
          geometry_.camera.width(),
          geometry_.camera.height(),
          geometry_.baseline};
}

RunRecord SlamPipeline::record(const RunSummary& summary) const {
  RunRecord record;
  record.version = options_.version;
  record.commit = options_.commit;
  record.mode = options_.sequential ? "sequential" : "threaded";
  record.selection = options_.frames;
  record.config_text = options_.config_text;
  record.complete = summary.complete;
  record.reason = summary.reason;
  record.summary.frames = summary.frames;
  record.summary.tracked = summary.tracked;
  record.summary.keyframes = summary.keyframes;
  record.summary.points = summary.points;
  record.summary.maps = summary.maps;
  record.summary.losses = summary.losses;
  record.summary.skipped_frames = summary.skipped_frames;
  record.summary.seconds = summary.seconds;
  record.skipped = reader_.skipped();
  record.frames = records_;
  for (const MapLink& link : tracking_.links()) record.links.push_back({link.from, link.to, link.frame});
  record.summary.returns = record.links.size();
  record.summary.lost_seconds = lost_seconds(records_);
  for (const FrameRecord& frame : records_) {
    record.summary.relocalisations += frame.relocalisation && frame.relocalisation->success ? 1 : 0;
  }
  record.keyframes = mapping_.records();
  for (const LoopRecord& loop : loop_.records()) (loop.merge ? record.merges : record.loops).push_back(loop);
  record.summary.loops = record.loops.size();
  record.summary.merges = record.merges.size();
  record.summary.cpu_seconds = cpu_.entries();
  record.summary.cpu_seconds.emplace_back("process", process_cpu_seconds());
  if (stream_) {
    record.summary.stream = stream_->socket().string();
    record.summary.stream_sent = stream_->counts().sent;
    record.summary.stream_dropped = stream_->counts().dropped;
  }
  return record;
}

RunSummary SlamPipeline::run() {
  std::exception_ptr error;
  open_view_outputs();
  {
    StageRunners runners = make_stage_runners(!options_.sequential, reader_, mapping_, loop_, cpu_);
    try {
      run_frames(runners);
      runners.mapping->finish();  // local mapping maps what is still queued, then stops
    } catch (...) {
      error = std::current_exception();
      stop_reason_ = "stopped by an error: " + error_message(error);
      try {
        runners.mapping->finish();
      } catch (...) {
        spdlog::debug("local mapping also failed while the run stopped");
      }
    }
    runners.frames->stop();
  }
  cpu_.add_this_thread("main");
  if (stream_) stream_->finish(records_.size());
  RunSummary summary = summarise();
  if (!records_.empty()) {
    RunRecord run_record = record(summary);
    try {
      write_run_outputs(options_.out, atlas_, tracking_.placements(), mapping_.retired(atlas_.size()), run_record);
      if (!options_.save_map.empty()) save_map();
      if (error)
        spdlog::warn("outputs of the {} frames before the error are in {}, marked complete: false", records_.size(),
                     options_.out.string());
    } catch (...) {
      if (!error) throw;
      spdlog::error("the outputs of the failed run could not be written: {}", error_message(std::current_exception()));
    }
  }
  if (error) std::rethrow_exception(error);
  return summary;
}

}  // namespace

RunSummary run_slam(const SlamConfig& config, const std::filesystem::path& dataset, const RunOptions& options) {
  if (options.out.empty()) throw Error("--out is required for a SLAM run (the folder for trajectories and run.json)");
  SlamPipeline pipeline(config, dataset, options);  // opens the dataset and loads the model first
  prepare_output_folder(options.out);               // then the output folder, before any frame
  return pipeline.run();
}

}  // namespace sp
