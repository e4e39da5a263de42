#pragma once
// What a SLAM run writes besides its trajectories (docs/formats.md): run.json (the run record:
// resolved config, summary, one record per frame and per keyframe mapped), map.ply (points and
// keyframe centres) and the saved exclusion masks. Plain data in, files out: this module knows
// nothing of maps or trackers, so the system assembles the records and io only writes them.
//
// run.json is written with nlohmann-json (the one JSON encoder of the C++ code). A run that did
// not finish (an error, an interrupt) is still written, with `complete: false` and the reason, so
// partial output never looks complete.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/timestamp.h"
#include "core/timing.h"
#include "io/frame_source.h"

namespace sp {

// One tracked (or not) frame.
// A relocalisation tried on a frame (tracking was lost, or a map started after a loss looked for
// the older ones).
struct RelocalisationRecord {
  bool success = false;
  std::size_t map = 0;  // where it succeeded (else the last map tried)
  std::size_t candidates = 0, inliers = 0;
  double ms = 0.0;
};

// One masked region judged by the motion check (dynamic/motion_check.h).
struct RegionRecord {
  std::int64_t track = -1;
  std::string label;  // the source instance covering most of it
  std::string state;  // untested, static, moving (after this frame)
  bool used = false;  // its features were given to tracking
  int area = 0;
  // Its points of the frame baseline_frames back projected into view and found where a still
  // point would be; the same against static_baseline_frames back.
  std::size_t features = 0, projected = 0, found = 0, projected_long = 0, found_long = 0;
};

// The depth test for unlabelled movers of one frame (dynamic.motion_check: full).
struct MoverRecord {
  std::size_t moved_px = 0;             // pixels that moved in (before cleaning and growing)
  std::size_t regions = 0;              // groups of them kept
  std::size_t masked_px = 0;            // pixels of the mover mask
  std::vector<double> moved_share;      // per baseline compared: the share of the cells that moved in
  std::size_t dropped_features = 0;     // this frame's features inside the previous frame's mover mask
  std::size_t erased_points = 0;        // map points this frame tracked on a mover, erased
  std::size_t seen_through_points = 0;  // map points seen through (free space now), erased
  std::size_t keyframe_keypoints = 0;   // keypoints of a keyframe made from this frame marked dynamic
  double ms = 0.0;
};

// The motion check of one frame (null in run.json when the check is off).
struct MotionCheckRecord {
  std::vector<RegionRecord> regions;
  std::size_t used_features = 0;                               // features inside the mask given to tracking
  std::size_t culled_points = 0;                               // map points erased because their region turned moving
  double background_found = 0.0, background_found_long = 0.0;  // the background's found share (the yardstick)
  double ms = 0.0;
  std::optional<MoverRecord> movers;  // motion_check: full
};

struct FrameRecord {
  std::size_t index = 0;
  Timestamp stamp;
  std::string state;    // tracking state (NOT_INITIALIZED, OK, RECENTLY_LOST, LOST)
  std::size_t map = 0;  // the atlas map the frame was tracked in
  std::size_t features = 0, with_depth = 0, matches = 0, inliers = 0;
  std::size_t masked_corners = 0;  // FAST corners the exclusion mask removed (all levels, before distribution)
  double masked_area = 0.0;        // share of the image excluded
  long mask_frame = -1;            // the frame whose segmentation gave this frame's mask; -1 none
  int mask_margin_px = 0;          // propagation margin of that mask
  std::size_t late_erased = 0;     // map points erased when a keyframe's own (late) segmentation arrived
  bool keyframe = false;
  std::optional<RelocalisationRecord> relocalisation;  // null: none tried
  std::optional<MotionCheckRecord> motion_check;
  double segment_ms = 0;  // the segmentation that arrived at this frame (its own frame's when sync)
  double mask_ms = 0, extract_ms = 0, depth_ms = 0, track_ms = 0, map_ms = 0, total_ms = 0;
  double masked_depth_ms = 0;  // the depth of the motion check's features inside the mask
  double mover_depth_ms = 0;   // motion_check: full: the depth image at 1/scale (stereo: block matching)
  // Inside track_ms: motion-model search, reference fallback, local-map search, pose optimisations,
  // map update (under the exclusive lock); the map locks' wait and hold times; the local map's size.
  double motion_ms = 0, reference_ms = 0, local_map_ms = 0, optimise_ms = 0, update_ms = 0;
  LockTimes shared_lock, exclusive_lock;
  std::size_t local_keyframes = 0, local_points = 0;
  double cpu_ms = 0;  // CPU time of the tracking thread for the frame (preparation + tracking)
  double rss_mb = 0;  // resident memory after the frame
};

// One keyframe through local mapping.
struct KeyframeRecord {
  std::size_t frame = 0;  // the frame it was made from
  std::size_t map = 0;
  std::int64_t keyframe = -1;
  std::size_t queue = 0;  // keyframes still waiting for local mapping when this one started
  std::size_t culled_points = 0, new_points = 0, fused = 0, ba_outliers = 0, culled_keyframes = 0;
  double ba_ms = 0, total_ms = 0;
  double cull_points_ms = 0, triangulate_ms = 0, fuse_ms = 0, connections_ms = 0, cull_keyframes_ms = 0;
  std::size_t ba_keyframes = 0, ba_fixed = 0, ba_points = 0, ba_observations = 0;  // local BA's size
  int ba_iterations = 0;
  LockTimes shared_lock, exclusive_lock;  // the map's locks, waited for and held
  double cpu_ms = 0;                      // CPU time of the mapping thread for the keyframe
};

// Global bundle adjustment after a loop correction.
struct GlobalBaRecord {
  bool applied = false;  // false: aborted by a newer loop (or the run ended first)
  std::size_t keyframes = 0, points = 0, observations = 0, propagated = 0;
  int iterations = 0;      // solver iterations over both passes
  bool converged = false;  // false: a pass stopped at loop.global_ba_iterations (or was aborted)
  double solve_ms = 0, apply_ms = 0;
};

// What a merge adds to its record (loop/map_merger.h): the map merged away and what moved.
struct MergeDetails {
  std::size_t from = 0;  // the map merged into LoopRecord::map (its candidate's ids are from's)
  std::size_t keyframes_moved = 0, points_moved = 0;
  bool moved_into_other = false;  // LoopRecord::map moved into from's frame (from is older)
  std::size_t welding_keyframes = 0, ba_outliers = 0;
};

// One loop closed (loop/loop_closer.h), or two maps merged (`merge`; the correction is then the
// change of frame of the map that moved, and correct_ms the whole merge).
struct LoopRecord {
  std::size_t frame = 0;  // the frame the loop's keyframe was made from
  std::size_t map = 0;
  std::int64_t keyframe = -1, candidate = -1;
  std::size_t candidate_frame = 0;  // the frame the candidate keyframe was made from
  double score = 0.0;
  std::size_t word_matches = 0, ransac_inliers = 0, inliers = 0, confirmations = 0;
  std::size_t window = 0, fused = 0, new_observations = 0, loop_links = 0, graph_keyframes = 0, graph_edges = 0;
  double translation_m = 0.0, rotation_deg = 0.0;  // the keyframe's correction
  double detect_ms = 0, correct_ms = 0;
  std::optional<GlobalBaRecord> global_ba;  // null: global BA off
  std::optional<MergeDetails> merge;
};

struct RunRecordSummary {
  std::size_t frames = 0, tracked = 0, keyframes = 0, points = 0, maps = 0, main_map = 0, losses = 0;
  std::size_t skipped_frames = 0;
  double seconds = 0.0;
  std::size_t relocalisations = 0;  // successful ones
  std::size_t returns = 0;          // relocalisations into an older map (a map started after a loss found its way back)
  double lost_seconds = 0.0;        // time between losing track and tracking again (or the end), summed
  std::size_t loops = 0;            // loops closed
  std::size_t merges = 0;           // maps merged into another (`maps` counts the maps left)
  // CPU time [s] per thread from the OS (main: preparation + tracking; reader, mapping, loop,
  // global_ba when threaded) and of the whole process (the rest: segmentation, OpenCV and solver
  // worker threads).
  std::vector<std::pair<std::string, double>> cpu_seconds{};
  // --stream: where the records went, how many the receiver took and how many were dropped.
  std::optional<std::string> stream;
  std::size_t stream_sent = 0, stream_dropped = 0;
};

// Tracking left map `from` for map `to` at frame `frame` (relocalised into an older map).
struct MapLinkRecord {
  std::size_t from = 0, to = 0, frame = 0;
};

struct RunRecord {
  std::string version;
  std::string commit;        // `git describe` of the source the binary was built from
  std::string mode;          // sequential or threaded
  FrameSelection selection;  // the frames of the dataset the run was given
  std::string config_text;   // the resolved configuration (YAML)
  bool complete = true;
  std::string reason;  // why the run ended early (complete == false)
  RunRecordSummary summary;
  std::vector<std::string> skipped;  // "file: reason" of each frame skipped under on_bad_frame: skip
  std::vector<FrameRecord> frames;
  std::vector<KeyframeRecord> keyframes;
  std::vector<MapLinkRecord> links;
  std::vector<LoopRecord> loops;
  std::vector<LoopRecord> merges;  // with `merge`
};

// Seconds without tracking after it had started: from the last tracked frame before each loss to
// the next tracked frame (or the last frame), summed.
double lost_seconds(const std::vector<FrameRecord>& frames);

// The run record as JSON text (what write_run_record writes).
std::string run_record_json(const RunRecord& record);
void write_run_record(const std::filesystem::path& path, const RunRecord& record);

// ASCII PLY: points in grey, then keyframe centres in red.
void write_map_ply(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& points,
                   const std::vector<Eigen::Vector3d>& keyframe_centres);

// An exclusion mask as an 8-bit PNG (255 = excluded); an empty mask is written as all zeros of `size`.
void write_mask_png(const std::filesystem::path& path, const cv::Mat& mask, cv::Size size);

// Creates `folder` (and parents) and checks that a file can be written in it; throws Error naming
// the folder otherwise. Called before any work, so a run fails early instead of at its end.
void prepare_output_folder(const std::filesystem::path& folder);

}  // namespace sp
