#include "system/slam_system.h"

#include "system/dataset_check.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <atomic>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "camera/depth_model.h"
#include "camera/stereo_rig.h"
#include "core/bounded_queue.h"
#include "core/error.h"
#include "dynamic/dynamic_masker.h"
#include "dynamic/segmentation_scheduler.h"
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
  long mask_frame = -1;      // the frame whose segmentation gave this frame's mask; -1 none
  int mask_margin_px = 0;    // propagation margin of that mask
  std::size_t late_erased = 0;  // map points erased when a keyframe's own (late) segmentation arrived
  bool keyframe = false;
  double segment_ms = 0;  // the segmentation that arrived at this frame (its own frame's when sync)
  double extract_ms = 0, depth_ms = 0, track_ms = 0, map_ms = 0, total_ms = 0, mask_ms = 0;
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

void save_mask(const std::filesystem::path& folder, const std::filesystem::path& image, const ExclusionMask& mask,
               cv::Size size) {
  std::filesystem::create_directories(folder);
  const std::filesystem::path file = folder / (image.stem().string() + ".png");
  const cv::Mat pixels = mask.empty() ? cv::Mat(cv::Mat::zeros(size, CV_8UC1)) : mask.pixels();
  if (!cv::imwrite(file.string(), pixels)) throw Error(file.string() + ": cannot write the mask");
}

// Frames in order. Threaded runs decode ahead in their own thread (image and depth PNG decoding
// is ~40 % of a frame's work in the tracking thread otherwise), behind a small bounded queue;
// sequential runs read in the caller's thread. A reader error reaches the caller in next().
class FramePrefetcher {
 public:
  FramePrefetcher(FrameReader& reader, bool threaded) : reader_(reader), queue_(kAhead) {
    if (!threaded) return;
    thread_ = std::thread([this] {
      try {
        while (auto frame = reader_.next()) {
          if (!queue_.push(std::move(*frame))) return;  // the consumer stopped early
        }
      } catch (...) {
        error_ = std::current_exception();
      }
      queue_.close();
    });
  }
  ~FramePrefetcher() { stop(); }
  FramePrefetcher(const FramePrefetcher&) = delete;
  FramePrefetcher& operator=(const FramePrefetcher&) = delete;

  std::optional<Frame> next() {
    if (!thread_.joinable()) return reader_.next();
    std::optional<Frame> frame = queue_.pop();
    if (!frame) {
      stop();
      if (error_) std::rethrow_exception(error_);
    }
    return frame;
  }
  // Stops and joins the reading thread (then reader.skipped() is final).
  void stop() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
  }

 private:
  static constexpr std::size_t kAhead = 3;  // decoded frames waiting at most
  FrameReader& reader_;
  BoundedQueue<Frame> queue_;
  std::exception_ptr error_;
  std::thread thread_;
};

// Tracked camera poses of recent frames: the rotation prior of mask propagation (the homography
// K R K^-1 of the camera's rotation from an earlier frame to the constant-velocity prediction of
// the current one).
class PoseHistory {
 public:
  explicit PoseHistory(const PinholeOptions& k) {
    K_ << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1;
  }
  void add(std::size_t frame, const SE3& T_cw) {
    poses_[frame] = T_cw;
    while (poses_.size() > kKept) poses_.erase(poses_.begin());
  }
  CameraPrior rotation_homography(std::size_t from, std::size_t to) const {
    const auto source = poses_.find(from);
    const auto last = poses_.find(to - 1);
    if (to == 0 || source == poses_.end() || last == poses_.end()) return std::nullopt;
    SE3 predicted = last->second;
    const auto before = poses_.find(to - 2);
    if (to >= 2 && before != poses_.end()) predicted = (last->second * before->second.inverse()) * last->second;
    const Eigen::Matrix3d R = predicted.linear() * source->second.linear().transpose();
    const Eigen::Matrix3d H = K_ * R * K_.inverse();
    cv::Matx33d out;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) out(r, c) = H(r, c);
    }
    return out;
  }

 private:
  static constexpr std::size_t kKept = 256;  // frames remembered (far more than any mask lag)
  Eigen::Matrix3d K_;
  std::map<std::size_t, SE3> poses_;
};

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
         << ", \"masked_area\": " << r.masked_area << ", \"mask_frame\": " << r.mask_frame
         << ", \"mask_margin_px\": " << r.mask_margin_px << ", \"late_erased_points\": " << r.late_erased
         << ", \"matches\": " << r.matches
         << ", \"inliers\": " << r.inliers << ", \"keyframe\": " << (r.keyframe ? "true" : "false")
         << ", \"times_ms\": {\"segment\": " << r.segment_ms << ", \"mask\": " << r.mask_ms
         << ", \"extract\": " << r.extract_ms << ", \"depth\": " << r.depth_ms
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
  const std::unique_ptr<DynamicMasker> masker = make_dynamic_masker(config.dynamic, !options.sequential);
  const double close_depth = geometry.rig ? config.tracking.close_depth_baselines * geometry.baseline
                                          : config.camera.depth_far;
  Tracker tracker(config.tracking, geometry.model, geometry.camera, close_depth, extractor.scales());
  Atlas atlas;
  PoseHistory poses(geometry.camera.intrinsics());
  std::map<std::size_t, std::pair<std::size_t, Id>> keyframe_of_frame;  // frame index -> (map, keyframe)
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
  FramePrefetcher frames(reader, !options.sequential);
  try {
    std::optional<Timestamp> first_stamp;
    const auto playback_start = Clock::now();
    while (auto frame = frames.next()) {
      if (options.realtime) {
        if (!first_stamp) first_stamp = frame->stamp;
        std::this_thread::sleep_until(playback_start + std::chrono::nanoseconds(frame->stamp.ns - first_stamp->ns));
      }
      FrameRecord record;
      record.index = frame->index;
      record.stamp = frame->stamp;
      const auto t0 = Clock::now();
      // Stereo: everything, masks included, happens in the rectified left image.
      cv::Mat left, right;
      if (geometry.rig) geometry.rig->rectify(grey_image(frame->image), grey_image(frame->right), left, right);
      const cv::Mat grey = geometry.rig ? left : grey_image(frame->image);
      ExclusionMask mask;
      if (masker) {
        const auto tm = Clock::now();
        const cv::Mat segmented = geometry.rig ? geometry.rig->rectify_left(frame->image) : frame->image;
        const FrameMask m = masker->mask_for({frame->index, source.index().frames[frame->index].primary, segmented, {}}, grey,
                                             [&](std::size_t from) { return poses.rotation_homography(from, frame->index); });
        mask = m.mask;
        if (!m.source_mask.empty()) {
          // A keyframe's own segmentation arrived late: its keypoints on people leave the map.
          const auto it = keyframe_of_frame.find(static_cast<std::size_t>(m.source_frame));
          if (it != keyframe_of_frame.end() && it->second.first + 1 == atlas.size()) {
            std::unique_lock lock(atlas.active().mutex());
            record.late_erased = atlas.active().mark_dynamic(it->second.second, m.source_mask);
          }
        }
        if (options.save_masks) save_mask(options.out / "masks", source.index().frames[frame->index].primary, mask, grey.size());
        record.masked_area = mask.empty() ? 0.0 : mask.excluded_fraction();
        record.mask_frame = m.source_frame;
        record.mask_margin_px = m.margin_px;
        record.segment_ms = m.segment_ms;
        record.mask_ms = milliseconds(tm, Clock::now());
      }
      const auto te = Clock::now();
      TrackingFrame tracking_frame;
      tracking_frame.index = frame->index;
      tracking_frame.stamp = frame->stamp;
      tracking_frame.mapping_queue = options.sequential ? 0 : queue.size();
      if (geometry.rig) {
        tracking_frame.features = extractor.extract(left, mask);
        const FeatureSet right_features = extractor.extract(right);
        record.extract_ms = milliseconds(te, Clock::now());
        const auto t1 = Clock::now();
        tracking_frame.depth = stereo_matcher->match(tracking_frame.features, right_features);
        record.depth_ms = milliseconds(t1, Clock::now());
      } else {
        tracking_frame.features = extractor.extract(grey, mask);
        record.extract_ms = milliseconds(te, Clock::now());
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
        poses.add(frame->index, result.T_cw);
        std::shared_lock lock(atlas.active().mutex());
        const KeyFrame* reference = atlas.active().keyframe(result.reference);
        if (reference) {
          record.reference = result.reference;
          record.T_cr = result.T_cw * reference->T_cw.inverse();
        }
        ++summary.tracked;
      }
      if (result.new_keyframe != kNoId) {
        keyframe_of_frame[frame->index] = {atlas.size() - 1, result.new_keyframe};
        if (masker) masker->keep(frame->index);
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
  frames.stop();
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
