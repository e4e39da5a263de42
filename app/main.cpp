// stillpoint-slam: command line -> config -> dataset -> outputs. The only place that exits: the
// library throws sp::Error, and main() turns it into one clear message and a non-zero exit code.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/core/version.hpp>

#include "core/error.h"
#include "guarded_main.h"
#include "stillpoint_commit.h"
#include "system/config.h"
#include "system/dataset_check.h"
#include "system/slam_system.h"

#ifndef STILLPOINT_VERSION
#define STILLPOINT_VERSION "unknown"
#endif

namespace {

constexpr int kExitInterrupted = 130;  // 128 + SIGINT, as shells report it

// Raised by SIGINT; the run ends after the current frame and writes its outputs marked incomplete.
// A lock-free atomic is the one kind of state a signal handler may touch.
std::atomic<bool> interrupt_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_interrupt(int) { interrupt_requested = true; }

struct Arguments {
  std::string config;
  std::string dataset;
  std::string out;
  std::string association;
  bool sequential = false;
  bool realtime = false;
  bool save_masks = false;
  bool save_features = false;
  std::filesystem::path stream;
  std::string load_map, save_map;
  bool localize = false;
  int threads = 0;
  sp::FrameSelection frames;
  bool dry_run = false;
  bool print_config = false;
  std::string log_level = "info";
  std::vector<std::string> overrides;
};

void add_options(CLI::App& app, Arguments& args) {
  app.add_option("--config", args.config, "run configuration (YAML, see configs/)")->required();
  app.add_option("--dataset", args.dataset, "dataset folder (TUM, EuRoC, KITTI or stillpoint layout)");
  app.add_option("--out", args.out, "output folder for trajectories and the run record");
  app.add_option("--association", args.association,
                 "TUM: an association file 't rgb t depth' to use instead of matching by time");
  app.add_option("--set", args.overrides,
                 "override a config value, KEY=VALUE (e.g. --set dynamic.enabled=true); repeatable");
  app.add_flag("--sequential", args.sequential, "run every stage on one thread in a fixed order");
  app.add_flag("--realtime", args.realtime,
               "deliver frames at the pace of their timestamps, like a live camera (threaded runs)")
      ->excludes("--sequential");
  app.add_flag("--save-masks", args.save_masks, "write each frame's exclusion mask to <out>/masks/");
  app.add_flag("--save-features", args.save_features,
               "write each frame's keypoints and the map points they tracked to <out>/features.jsonl "
               "(for `stillpoint view`)");
  app.add_option("--stream", args.stream,
                 "send each frame (pose, keypoints, mask) to this Unix datagram socket, bound by `stillpoint view "
                 "--live SOCKET`; never waits for it (records it cannot take are dropped and counted in run.json)");
  CLI::Option* load =
      app.add_option("--load-map", args.load_map, "start from a map file (--save-map of an earlier run)");
  app.add_option("--save-map", args.save_map, "write the atlas (every map) to this file at the end");
  app.add_flag("--localize", args.localize,
               "localisation only: track and relocalise in the --load-map map, add no keyframe or point")
      ->needs(load);
  app.add_option("--threads", args.threads,
                 "threads of OpenCV's parallel loops (ORB levels, DNN layers); 0: OpenCV's default (all cores)")
      ->check(sp::app::at_least(0));
  app.add_option("--max-frames", args.frames.max_frames, "process at most N frames")->check(sp::app::at_least(1));
  app.add_option("--start-frame", args.frames.start, "skip the first N frames")->check(sp::app::at_least(0));
  app.add_option("--stride", args.frames.stride,
                 "use every Nth frame from the start frame (stamps kept): faster motion from the same sequence")
      ->check(sp::app::at_least(1));
  app.add_flag("--dry-run", args.dry_run, "validate the config and every dataset frame, print a summary");
  app.add_flag("--print-config", args.print_config, "print the resolved configuration as YAML");
  sp::app::add_log_level_option(app, args.log_level);
  app.set_version_flag("--version", std::string("stillpoint-slam ") + STILLPOINT_VERSION + " (" + STILLPOINT_COMMIT +
                                        ")\nOpenCV " + CV_VERSION);
}

int run(const Arguments& args) {
  sp::app::set_log_level(args.log_level);
  if (args.threads > 0) cv::setNumThreads(args.threads);
  const sp::SlamConfig config = sp::load_config(args.config, args.overrides);
  for (const std::string& note : sp::ignored_settings(config)) spdlog::warn("{}: {}", args.config, note);
  if (args.print_config) std::cout << sp::config_to_yaml(config);
  if (args.dataset.empty()) {
    if (args.print_config) return 0;
    throw sp::Error("--dataset is required (the dataset folder to run on)");
  }
  sp::DatasetCheckOptions check_options;
  check_options.association_file = args.association;
  check_options.frames = args.frames;
  if (!args.dry_run) {
    sp::RunOptions run_options;
    run_options.out = args.out;
    run_options.association_file = args.association;
    run_options.sequential = args.sequential;
    run_options.realtime = args.realtime;
    run_options.save_masks = args.save_masks;
    run_options.save_features = args.save_features;
    run_options.stream = args.stream;
    run_options.frames = args.frames;
    run_options.load_map = args.load_map;
    run_options.save_map = args.save_map;
    run_options.localize = args.localize;
    run_options.version = STILLPOINT_VERSION;
    run_options.commit = STILLPOINT_COMMIT;
    run_options.config_text = sp::config_to_yaml(config);
    run_options.interrupt = &interrupt_requested;
    std::signal(SIGINT, on_interrupt);
    const sp::RunSummary summary = sp::run_slam(config, args.dataset, run_options);
    std::signal(SIGINT, SIG_DFL);
    std::printf("frames %zu, tracked %zu, keyframes %zu, points %zu, maps %zu, losses %zu, %.1f s (%.1f fps)\n",
                summary.frames, summary.tracked, summary.keyframes, summary.points, summary.maps, summary.losses,
                summary.seconds, summary.frames / std::max(summary.seconds, 1e-9));
    if (!summary.complete) {
      std::printf("incomplete run (%s): outputs in %s are marked complete: false\n", summary.reason.c_str(),
                  args.out.c_str());
      return kExitInterrupted;
    }
    std::printf("outputs in %s\n", args.out.c_str());
    return 0;
  }
  const sp::DatasetSummary summary = sp::check_dataset(config, args.dataset, check_options);
  for (const std::string& problem : summary.problems) spdlog::warn("skipped: {}", problem);
  std::cout << sp::format_summary(summary) << sp::describe_masking(config.dynamic) << sp::describe_place(config.place)
            << sp::describe_loop(config.loop, config.place);
  return 0;
}

}  // namespace

// The option definitions (CLI11) throw only for a programming error in them; everything that runs
// is inside guarded_main, which turns every exception into a message and an exit code.
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  CLI::App app{"Stillpoint visual SLAM (RGB-D and stereo) with dynamic-object masking"};
  Arguments args;
  add_options(app, args);
  return sp::app::guarded_main("stillpoint-slam", app, argc, argv, [&] { return run(args); });
}
