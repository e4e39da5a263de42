#include "io/run_record.h"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <system_error>

#include "core/error.h"
#include "io/trajectory.h"

namespace sp {

namespace {

using nlohmann::ordered_json;

// A timestamp as a JSON number with the dataset's digits (9 decimals from integer nanoseconds).
ordered_json stamp_number(Timestamp t) { return ordered_json::parse(format_seconds(t)); }

ordered_json lock_json(const LockTimes& times) {
  return {{"wait_ms", times.wait_ms}, {"hold_ms", times.hold_ms}, {"longest_hold_ms", times.longest_hold_ms}};
}

ordered_json movers_json(const std::optional<MoverRecord>& movers) {
  if (!movers) return ordered_json();
  return {{"moved_px", movers->moved_px},
          {"regions", movers->regions},
          {"masked_px", movers->masked_px},
          {"moved_share", movers->moved_share},
          {"dropped_features", movers->dropped_features},
          {"erased_points", movers->erased_points},
          {"seen_through_points", movers->seen_through_points},
          {"keyframe_keypoints", movers->keyframe_keypoints},
          {"ms", movers->ms}};
}

ordered_json motion_check_json(const std::optional<MotionCheckRecord>& check) {
  if (!check) return ordered_json();
  ordered_json regions = ordered_json::array();
  std::size_t judged_static = 0, judged_moving = 0;
  for (const RegionRecord& region : check->regions) {
    judged_static += region.state == "static";
    judged_moving += region.state == "moving";
    regions.push_back({{"track", region.track},
                       {"label", region.label},
                       {"state", region.state},
                       {"used", region.used},
                       {"area", region.area},
                       {"features", region.features},
                       {"projected", region.projected},
                       {"found", region.found},
                       {"projected_long", region.projected_long},
                       {"found_long", region.found_long}});
  }
  return {{"instances", check->regions.size()},
          {"static", judged_static},
          {"moving", judged_moving},
          {"used_features", check->used_features},
          {"culled_points", check->culled_points},
          {"background_found", check->background_found},
          {"background_found_long", check->background_found_long},
          {"ms", check->ms},
          {"movers", movers_json(check->movers)},
          {"regions", regions}};
}

ordered_json frame_json(const FrameRecord& r) {
  return {{"index", r.index},
          {"t", stamp_number(r.stamp)},
          {"state", r.state},
          {"map", r.map},
          {"features", r.features},
          {"with_depth", r.with_depth},
          {"masked_corners", r.masked_corners},
          {"masked_area", r.masked_area},
          {"mask_frame", r.mask_frame},
          {"mask_margin_px", r.mask_margin_px},
          {"late_erased_points", r.late_erased},
          {"matches", r.matches},
          {"inliers", r.inliers},
          {"keyframe", r.keyframe},
          {"motion_check", motion_check_json(r.motion_check)},
          {"relocalised", r.relocalisation ? ordered_json{{"success", r.relocalisation->success},
                                                          {"map", r.relocalisation->map},
                                                          {"candidates", r.relocalisation->candidates},
                                                          {"inliers", r.relocalisation->inliers},
                                                          {"ms", r.relocalisation->ms}}
                                           : ordered_json()},
          {"times_ms",
           {{"segment", r.segment_ms},
            {"mask", r.mask_ms},
            {"extract", r.extract_ms},
            {"depth_masked", r.masked_depth_ms},
            {"depth_movers", r.mover_depth_ms},
            {"depth", r.depth_ms},
            {"track", r.track_ms},
            {"track_motion", r.motion_ms},
            {"track_reference", r.reference_ms},
            {"track_local_map", r.local_map_ms},
            {"track_optimise", r.optimise_ms},
            {"track_update", r.update_ms},
            {"lock_wait", r.shared_lock.wait_ms + r.exclusive_lock.wait_ms},
            {"map", r.map_ms},
            {"total", r.total_ms}}},
          {"cpu_ms", r.cpu_ms},
          {"locks", {{"shared", lock_json(r.shared_lock)}, {"exclusive", lock_json(r.exclusive_lock)}}},
          {"local_map", {{"keyframes", r.local_keyframes}, {"points", r.local_points}}},
          {"rss_mb", r.rss_mb}};
}

ordered_json keyframe_json(const KeyframeRecord& k) {
  return {{"frame", k.frame},
          {"map", k.map},
          {"keyframe", k.keyframe},
          {"queue", k.queue},
          {"culled_points", k.culled_points},
          {"new_points", k.new_points},
          {"fused_points", k.fused},
          {"ba_outliers", k.ba_outliers},
          {"culled_keyframes", k.culled_keyframes},
          {"ba",
           {{"keyframes", k.ba_keyframes},
            {"fixed", k.ba_fixed},
            {"points", k.ba_points},
            {"observations", k.ba_observations},
            {"iterations", k.ba_iterations}}},
          {"times_ms",
           {{"cull_points", k.cull_points_ms},
            {"triangulate", k.triangulate_ms},
            {"fuse", k.fuse_ms},
            {"connections", k.connections_ms},
            {"ba", k.ba_ms},
            {"cull_keyframes", k.cull_keyframes_ms},
            {"lock_wait", k.shared_lock.wait_ms + k.exclusive_lock.wait_ms},
            {"exclusive_hold", k.exclusive_lock.hold_ms},
            {"total", k.total_ms}}},
          {"cpu_ms", k.cpu_ms},
          {"locks", {{"shared", lock_json(k.shared_lock)}, {"exclusive", lock_json(k.exclusive_lock)}}}};
}

ordered_json cpu_json(const std::vector<std::pair<std::string, double>>& seconds) {
  ordered_json out = ordered_json::object();
  for (const auto& [name, value] : seconds) out[name] = value;
  return out;
}

ordered_json summary_json(const RunRecordSummary& s) {
  return {
      {"frames", s.frames},
      {"tracked", s.tracked},
      {"keyframes", s.keyframes},
      {"points", s.points},
      {"maps", s.maps},
      {"main_map", s.main_map},
      {"losses", s.losses},
      {"skipped_frames", s.skipped_frames},
      {"seconds", s.seconds},
      {"relocalisations", s.relocalisations},
      {"returns", s.returns},
      {"lost_seconds", s.lost_seconds},
      {"loops", s.loops},
      {"merges", s.merges},
      {"cpu_seconds", cpu_json(s.cpu_seconds)},
      {"stream", s.stream ? ordered_json{{"socket", *s.stream}, {"sent", s.stream_sent}, {"dropped", s.stream_dropped}}
                          : ordered_json()}};
}

ordered_json global_ba_json(const std::optional<GlobalBaRecord>& g) {
  if (!g) return nullptr;
  return {{"applied", g->applied},
          {"keyframes", g->keyframes},
          {"points", g->points},
          {"observations", g->observations},
          {"propagated_keyframes", g->propagated},
          {"iterations", g->iterations},
          {"converged", g->converged},
          {"times_ms", {{"solve", g->solve_ms}, {"apply", g->apply_ms}}}};
}

ordered_json loop_json(const LoopRecord& l) {
  ordered_json out{{"frame", l.frame},
                   {"map", l.map},
                   {"keyframe", l.keyframe},
                   {"candidate", l.candidate},
                   {"candidate_frame", l.candidate_frame},
                   {"score", l.score},
                   {"word_matches", l.word_matches},
                   {"ransac_inliers", l.ransac_inliers},
                   {"inliers", l.inliers},
                   {"confirmations", l.confirmations},
                   {"window", l.window},
                   {"fused_points", l.fused},
                   {"new_observations", l.new_observations},
                   {"loop_links", l.loop_links},
                   {"graph", {{"keyframes", l.graph_keyframes}, {"edges", l.graph_edges}}},
                   {"correction", {{"translation_m", l.translation_m}, {"rotation_deg", l.rotation_deg}}},
                   {"times_ms", {{"detect", l.detect_ms}, {l.merge ? "merge" : "correct", l.correct_ms}}},
                   {"global_ba", global_ba_json(l.global_ba)}};
  if (l.merge) {
    out["from_map"] = l.merge->from;
    out["moved"] = {{"keyframes", l.merge->keyframes_moved}, {"points", l.merge->points_moved}};
    out["frame_kept"] = l.merge->moved_into_other ? "from_map" : "map";
    out["welding"] = {{"keyframes", l.merge->welding_keyframes}, {"ba_outliers", l.merge->ba_outliers}};
  }
  return out;
}

ordered_json loops_json(const std::vector<LoopRecord>& loops) {
  ordered_json out = ordered_json::array();
  for (const LoopRecord& l : loops) out.push_back(loop_json(l));
  return out;
}

// One line per frame and keyframe record, so the file reads (and diffs) line by line.
std::string one_per_line(const std::vector<ordered_json>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ",\n    " : "\n    ") + items[i].dump();
  return out + (items.empty() ? "]" : "\n  ]");
}

ordered_json links_json(const std::vector<MapLinkRecord>& links) {
  ordered_json out = ordered_json::array();
  for (const MapLinkRecord& link : links) out.push_back({{"from", link.from}, {"to", link.to}, {"frame", link.frame}});
  return out;
}

// max_frames is null when the run was given every frame from the start on.
ordered_json selection_json(const FrameSelection& selection) {
  return {{"start_frame", selection.start},
          {"stride", selection.stride},
          {"max_frames", selection.max_frames == SIZE_MAX ? ordered_json() : ordered_json(selection.max_frames)}};
}

}  // namespace

std::string run_record_json(const RunRecord& record) {
  const ordered_json head{{"format", "stillpoint-run"},
                          {"version", record.version},
                          {"commit", record.commit},
                          {"mode", record.mode},
                          {"selection", selection_json(record.selection)},
                          {"complete", record.complete},
                          {"reason", record.reason},
                          {"config", record.config_text},
                          {"summary", summary_json(record.summary)},
                          {"map_links", links_json(record.links)},
                          {"loops", loops_json(record.loops)},
                          {"merges", loops_json(record.merges)},
                          {"skipped", record.skipped}};
  std::string out = "{";
  for (const auto& [key, value] : head.items()) out += "\n  " + ordered_json(key).dump() + ": " + value.dump() + ",";
  std::vector<ordered_json> frames, keyframes;
  for (const FrameRecord& r : record.frames) frames.push_back(frame_json(r));
  for (const KeyframeRecord& k : record.keyframes) keyframes.push_back(keyframe_json(k));
  out += "\n  \"frames\": " + one_per_line(frames) + ",\n  \"keyframes\": " + one_per_line(keyframes) + "\n}\n";
  return out;
}

double lost_seconds(const std::vector<FrameRecord>& frames) {
  double total = 0.0;
  bool tracked_once = false, lost = false;
  double last_tracked = 0.0;  // stamp of the last tracked frame (the start of a loss)
  for (const FrameRecord& frame : frames) {
    const double t = frame.stamp.seconds();
    if (frame.state == "OK") {
      if (lost) total += t - last_tracked;
      lost = false;
      tracked_once = true;
      last_tracked = t;
    } else {
      lost = lost || tracked_once;
    }
  }
  if (lost) total += frames.back().stamp.seconds() - last_tracked;
  return total;
}

void write_run_record(const std::filesystem::path& path, const RunRecord& record) {
  write_file_atomically(path, run_record_json(record));
}

void write_map_ply(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& points,
                   const std::vector<Eigen::Vector3d>& keyframe_centres) {
  std::ostringstream ply;
  ply << "ply\nformat ascii 1.0\ncomment Stillpoint map: points, then keyframe centres (red)\nelement vertex "
      << points.size() + keyframe_centres.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
         "property uchar blue\nend_header\n";
  char line[160];
  for (const Eigen::Vector3d& p : points) {
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f 200 200 200\n", p.x(), p.y(), p.z());
    ply << line;
  }
  for (const Eigen::Vector3d& c : keyframe_centres) {
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f 255 0 0\n", c.x(), c.y(), c.z());
    ply << line;
  }
  write_file_atomically(path, ply.str());
}

void write_mask_png(const std::filesystem::path& path, const cv::Mat& mask, cv::Size size) {
  std::error_code error;
  std::filesystem::create_directories(path.parent_path(), error);
  const cv::Mat pixels = mask.empty() ? cv::Mat(cv::Mat::zeros(size, CV_8UC1)) : mask;
  bool written = false;
  try {
    written = cv::imwrite(path.string(), pixels);
  } catch (const cv::Exception& e) {
    throw Error(path.string() + ": cannot write the mask: " + e.what());
  }
  if (!written) throw Error(path.string() + ": cannot write the mask");
}

void prepare_output_folder(const std::filesystem::path& folder) {
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error || !std::filesystem::is_directory(folder)) {
    throw Error(folder.string() + ": cannot create the output folder" + (error ? ": " + error.message() : ""));
  }
  const std::filesystem::path probe = folder / ".stillpoint-write-test";
  {
    std::ofstream out(probe);
    if (!out || !(out << "ok") || !out.flush()) {
      throw Error(folder.string() + ": the output folder is not writable");
    }
  }
  std::filesystem::remove(probe, error);
}

}  // namespace sp
