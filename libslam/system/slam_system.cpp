#include "system/slam_system.h"

#include "system/dataset_check.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <atomic>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "camera/depth_model.h"
#include "camera/stereo_rig.h"
#include "core/bounded_queue.h"
#include "core/error.h"
#include "dynamic/mask_source.h"
#include "feature/measurements.h"
#include "feature/stereo_matcher.h"
#include "io/frame_source.h"
#include "io/trajectory.h"
#include "mapping/local_mapper.h"
#include "tracking/tracker.h"

namespace sp {

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kKeyframeQueue = 8;     // keyframes waiting for local mapping at most
constexpr std::size_t kProgressEvery = 30;    // frames between progress lines

double milliseconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct FrameRecord {
  std::size_t index = 0;
  Timestamp stamp;
  TrackingState state = TrackingState::NotInitialized;
  std::size_t map = 0;
  Id reference = kNoId;
  SE3 T_cr = SE3::Identity();  // pose relative to the reference keyframe
  std::size_t features = 0, with_depth = 0, matches = 0, inliers = 0, masked_features = 0;
  double masked_area = 0.0;  // share of the image excluded
  bool keyframe = false;
  double extract_ms = 0, depth_ms = 0, track_ms = 0, map_ms = 0, total_ms = 0;
  double rss_mb = 0;  // resident memory after the frame
};

// Resident set size of this process [MB] from /proc/self/statm (0 where it is not available).
double resident_mb() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return 0.0;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// The camera geometry a run sees: the (undistorted or rectified) pinhole model, bf, baseline.
struct Geometry {
  PinholeCamera camera;  // what the extractor undistorts with
  ProjectionModel model;
  double baseline = 0.0;
  std::optional<StereoRig> rig;
};

Geometry make_geometry(const CameraOptions& camera) {
  Geometry g;
  if (camera.type == SensorType::Stereo) {
    g.rig.emplace(camera);
    g.camera = g.rig->rectified();
    g.baseline = g.rig->baseline();
  } else {
    g.camera = PinholeCamera(camera.left, camera.width, camera.height);
    g.baseline = camera.virtual_baseline;
  }
  const PinholeOptions& k = g.camera.intrinsics();
  g.model = ProjectionModel{k.fx, k.fy, k.cx, k.cy, k.fx * g.baseline};
  return g;
}

cv::Mat grey_of(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

// Final world pose of a keyframe, following culled keyframes through their parents.
std::optional<SE3> keyframe_pose(const Map& map, const std::map<Id, std::pair<Id, SE3>>& retired, Id id) {
  SE3 chain = SE3::Identity();
  for (int hops = 0; hops < 100000; ++hops) {
    if (const KeyFrame* k = map.keyframe(id)) return chain * k->T_cw;
    const auto it = retired.find(id);
    if (it == retired.end()) return std::nullopt;
    chain = chain * it->second.second;
    id = it->second.first;
  }
  return std::nullopt;
}

std::string json_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

void write_outputs(const std::filesystem::path& out, const Atlas& atlas, const std::vector<FrameRecord>& records,
                   const std::vector<std::map<Id, std::pair<Id, SE3>>>& retired, const RunOptions& options,
                   const RunSummary& summary) {
  std::filesystem::create_directories(out);
  // The main map is the one with the most keyframes; other maps get their own trajectory file.
  std::size_t main = 0;
  for (std::size_t m = 0; m < atlas.size(); ++m) {
    if (atlas.maps()[m].keyframes().size() > atlas.maps()[main].keyframes().size()) main = m;
  }
  for (std::size_t m = 0; m < atlas.size(); ++m) {
    std::vector<StampedPose> poses;
    for (const FrameRecord& r : records) {
      if (r.state != TrackingState::Ok || r.map != m) continue;
      const auto T_rw = keyframe_pose(atlas.maps()[m], retired[m], r.reference);
      if (T_rw) poses.push_back({r.stamp, (r.T_cr * *T_rw).inverse()});
    }
    const std::string suffix = m == main ? "" : "_map" + std::to_string(m);
    write_tum_trajectory(out / ("CameraTrajectory" + suffix + ".txt"), poses);
    std::vector<StampedPose> keyframes;
    for (const auto& [id, k] : atlas.maps()[m].keyframes()) keyframes.push_back({k.stamp, k.T_cw.inverse()});
    write_tum_trajectory(out / ("KeyFrameTrajectory" + suffix + ".txt"), keyframes);
  }
  const Map& map = atlas.maps()[main];
  std::ostringstream ply;
  ply << "ply\nformat ascii 1.0\ncomment Stillpoint map: points, then keyframe centres (red)\nelement vertex "
      << map.points().size() + map.keyframes().size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
         "property uchar blue\nend_header\n";
  char line[160];
  for (const auto& [id, p] : map.points()) {
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f 200 200 200\n", p.position.x(), p.position.y(), p.position.z());
    ply << line;
  }
  for (const auto& [id, k] : map.keyframes()) {
    const Eigen::Vector3d c = k.centre();
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f 255 0 0\n", c.x(), c.y(), c.z());
    ply << line;
  }
  write_file_atomically(out / "map.ply", ply.str());
  std::ostringstream json;
  json << "{\n  \"format\": \"stillpoint-run\",\n  \"version\": \"" << json_escape(options.version)
       << "\",\n  \"mode\": \"" << (options.sequential ? "sequential" : "threaded") << "\",\n  \"config\": \""
       << json_escape(options.config_text) << "\",\n  \"summary\": {\"frames\": " << summary.frames
       << ", \"tracked\": " << summary.tracked << ", \"keyframes\": " << summary.keyframes
       << ", \"points\": " << summary.points << ", \"maps\": " << summary.maps << ", \"main_map\": " << main
       << ", \"losses\": " << summary.losses << ", \"skipped_frames\": " << summary.skipped_frames
       << ", \"seconds\": " << summary.seconds << "},\n  \"frames\": [";
  for (std::size_t i = 0; i < records.size(); ++i) {
    const FrameRecord& r = records[i];
    json << (i ? ",\n    " : "\n    ") << "{\"index\": " << r.index << ", \"t\": " << format_seconds(r.stamp)
         << ", \"state\": \""
         << to_string(r.state) << "\", \"map\": " << r.map << ", \"features\": " << r.features
         << ", \"with_depth\": " << r.with_depth << ", \"masked_features\": " << r.masked_features
         << ", \"masked_area\": " << r.masked_area << ", \"matches\": " << r.matches
         << ", \"inliers\": " << r.inliers << ", \"keyframe\": " << (r.keyframe ? "true" : "false")
         << ", \"times_ms\": {\"extract\": " << r.extract_ms << ", \"depth\": " << r.depth_ms
         << ", \"track\": " << r.track_ms << ", \"map\": " << r.map_ms << ", \"total\": " << r.total_ms
         << "}, \"rss_mb\": " << r.rss_mb << "}";
  }
  json << "\n  ]\n}\n";
  write_file_atomically(out / "run.json", json.str());
}

}  // namespace

RunSummary run_slam(const SlamConfig& config, const std::filesystem::path& dataset, const RunOptions& options) {
  if (options.out.empty()) throw Error("--out is required for a SLAM run (the folder for trajectories and run.json)");
  const FrameSource source(open_dataset(config, dataset, options.association_file),
                           cv::Size(config.camera.width, config.camera.height));
  const Geometry geometry = make_geometry(config.camera);
  const OrbExtractor extractor(config.orb, geometry.camera);
  StereoMatchOptions stereo_options;
  stereo_options.min_depth = config.camera.depth_near;
  stereo_options.max_depth = config.camera.depth_far;
  const std::optional<StereoMatcher> stereo_matcher =
      geometry.rig ? std::optional<StereoMatcher>(StereoMatcher(stereo_options, geometry.model.bf, extractor.scales()))
                   : std::nullopt;
  const DepthModel depth_model = DepthModel::from_rgbd(config.camera);
  const std::unique_ptr<MaskSourceBase> masks = make_mask_source(config.dynamic);
  const double close_depth = geometry.rig ? config.tracking.close_depth_baselines * geometry.baseline
                                          : config.camera.depth_far;
  Tracker tracker(config.tracking, geometry.model, geometry.camera, close_depth, extractor.scales());
  Atlas atlas;
  std::vector<std::unique_ptr<LocalMapper>> mappers;
  mappers.push_back(std::make_unique<LocalMapper>(config.mapping, geometry.model, geometry.camera, extractor.scales()));
  std::vector<FrameRecord> records;
  RunSummary summary;
  const auto started = Clock::now();

  // Threaded mode: local mapping drains keyframe ids from the queue in its own thread.
  BoundedQueue<std::pair<std::size_t, Id>> queue(kKeyframeQueue);
  std::exception_ptr mapping_error;
  std::atomic<bool> newer_keyframe{false};  // raised when a keyframe is queued: local BA yields
  std::mutex mapper_lock;  // guards `mappers` growth against the mapping thread's lookup
  std::thread mapping_thread;
  if (!options.sequential) {
    mapping_thread = std::thread([&] {
      try {
        while (auto job = queue.pop()) {
          LocalMapper* mapper;
          {
            std::lock_guard lock(mapper_lock);
            mapper = mappers[job->first].get();
          }
          newer_keyframe = false;
          mapper->process(job->second, atlas.map(job->first), &newer_keyframe);
        }
      } catch (...) {
        mapping_error = std::current_exception();
        queue.close();
      }
    });
  }
  FrameReader reader(source, config.dataset.on_bad_frame, options.start_frame, options.max_frames);
  try {
    while (auto frame = reader.next()) {
      FrameRecord record;
      record.index = frame->index;
      record.stamp = frame->stamp;
      const auto t0 = Clock::now();
      ExclusionMask mask;
      if (masks) {
        mask = masks->mask_for(source.index().frames[frame->index].primary, frame->image);
        record.masked_area = mask.excluded_fraction();
      }
      TrackingFrame tracking_frame;
      tracking_frame.index = frame->index;
      tracking_frame.stamp = frame->stamp;
      tracking_frame.mapping_queue = options.sequential ? 0 : queue.size();
      if (geometry.rig) {
        cv::Mat left, right;
        geometry.rig->rectify(grey_of(frame->image), grey_of(frame->right), left, right);
        if (geometry.rig->needs_rectification() && !mask.empty()) {
          throw ConfigError("dynamic masks on raw (unrectified) stereo are not supported yet: masks are in raw "
                            "left-image pixels, features in rectified ones");
        }
        tracking_frame.features = extractor.extract(left, mask);
        const FeatureSet right_features = extractor.extract(right);
        record.extract_ms = milliseconds(t0, Clock::now());
        const auto t1 = Clock::now();
        tracking_frame.depth = stereo_matcher->match(tracking_frame.features, right_features);
        record.depth_ms = milliseconds(t1, Clock::now());
      } else {
        tracking_frame.features = extractor.extract(grey_of(frame->image), mask);
        record.extract_ms = milliseconds(t0, Clock::now());
        const auto t1 = Clock::now();
        tracking_frame.depth = rgbd_measurements(tracking_frame.features, frame->depth, depth_model);
        record.depth_ms = milliseconds(t1, Clock::now());
      }
      record.features = tracking_frame.features.size();
      record.masked_features = tracking_frame.features.masked_out;
      record.with_depth = tracking_frame.depth.matched();
      const auto t2 = Clock::now();
      const TrackResult result = tracker.track(std::move(tracking_frame), atlas);
      record.track_ms = milliseconds(t2, Clock::now());
      if (result.new_map) {
        std::lock_guard lock(mapper_lock);
        mappers.push_back(std::make_unique<LocalMapper>(config.mapping, geometry.model, geometry.camera, extractor.scales()));
        ++summary.losses;
      }
      record.state = result.state;
      record.map = atlas.size() - 1;
      record.matches = result.matches;
      record.inliers = result.inliers;
      record.keyframe = result.new_keyframe != kNoId;
      if (result.state == TrackingState::Ok) {
        std::shared_lock lock(atlas.active().mutex());
        const KeyFrame* reference = atlas.active().keyframe(result.reference);
        if (reference) {
          record.reference = result.reference;
          record.T_cr = result.T_cw * reference->T_cw.inverse();
        }
        ++summary.tracked;
      }
      if (result.new_keyframe != kNoId) {
        const auto t3 = Clock::now();
        if (options.sequential) {
          mappers.back()->process(result.new_keyframe, atlas.active());
        } else {
          newer_keyframe = true;
          if (!queue.push({atlas.size() - 1, result.new_keyframe})) break;  // mapping failed: rethrown below
        }
        record.map_ms = milliseconds(t3, Clock::now());
      }
      record.total_ms = milliseconds(t0, Clock::now());
      record.rss_mb = resident_mb();
      records.push_back(record);
      if (options.progress && records.size() % kProgressEvery == 0) {
        const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
        std::fprintf(stderr, "frame %zu/%zu  %.1f fps  %s  map %zu: %zu keyframes, %zu points\n", records.size(),
                     source.size(), records.size() / seconds, to_string(result.state), atlas.size() - 1,
                     atlas.active().keyframes().size(), atlas.active().points().size());
      }
    }
  } catch (...) {
    queue.close();
    if (mapping_thread.joinable()) mapping_thread.join();
    throw;
  }
  queue.close();  // the mapper still processes what is queued, then stops
  if (mapping_thread.joinable()) mapping_thread.join();
  if (mapping_error) std::rethrow_exception(mapping_error);
  summary.frames = records.size();
  summary.skipped_frames = reader.skipped().size();
  summary.maps = atlas.size();
  for (const Map& map : atlas.maps()) {
    summary.keyframes += map.keyframes().size();
    summary.points += map.points().size();
  }
  summary.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  std::vector<std::map<Id, std::pair<Id, SE3>>> retired;
  for (const auto& mapper : mappers) retired.push_back(mapper->retired());
  while (retired.size() < atlas.size()) retired.emplace_back();
  write_outputs(options.out, atlas, records, retired, options, summary);
  return summary;
}

}  // namespace sp
