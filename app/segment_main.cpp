// stillpoint-segment: the `dynamic` section's masks without SLAM (see system/segment_run.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "core/error.h"
#include "guarded_main.h"
#include "system/config.h"
#include "system/segment_run.h"

namespace {

struct Arguments {
  std::string config;
  std::vector<std::string> overrides;
  std::vector<std::string> images;
  std::string dataset;
  std::string out;
  std::size_t max_frames = SIZE_MAX;
  int repeat = 1;
  bool dump_outputs = false;
  std::string log_level = "info";
};

int run(const Arguments& args) {
  sp::app::set_log_level(args.log_level);
  const sp::SlamConfig config = sp::load_config(args.config, args.overrides);
  sp::SegmentRunOptions options;
  options.out = args.out;
  options.dataset = args.dataset;
  options.max_frames = args.max_frames;
  options.repeat = args.repeat;
  options.dump_outputs = args.dump_outputs;
  for (const std::string& image : args.images) options.images.emplace_back(image);
  const sp::SegmentRunSummary summary = sp::run_segmentation(config, options);
  std::printf("frames %zu, segmentations %zu, median segmentation %.1f ms\noutputs in %s\n", summary.frames,
              summary.segmentations, summary.median_segment_ms, args.out.c_str());
  return 0;
}

}  // namespace

// The option definitions (CLI11) throw only for a programming error in them; everything that runs
// is inside guarded_main, which turns every exception into a message and an exit code.
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  CLI::App app{"Stillpoint masks without SLAM: segment images or a dataset with the config's dynamic section"};
  Arguments args;
  app.add_option("--config", args.config, "configuration whose `dynamic` (and camera/dataset) sections are used")
      ->required();
  app.add_option("--set", args.overrides, "override a config value, KEY=VALUE (repeatable)");
  app.add_option("--image", args.images, "image file(s), each segmented on its own");
  CLI::Option* dataset =
      app.add_option("--dataset", args.dataset, "dataset folder, segmented the way a --sequential SLAM run sees it");
  app.add_option("--out", args.out, "output folder (masks/ and segmentation.json)")->required();
  app.add_option("--max-frames", args.max_frames, "dataset: at most N frames")->check(sp::app::at_least(1));
  app.add_flag("--dump-outputs", args.dump_outputs, "images: also write the raw network outputs as .npy (raw/)")
      ->excludes(dataset);
  app.add_option("--repeat", args.repeat, "images: segment each this many times (timing)")
      ->check(sp::app::at_least(1))
      ->excludes(dataset);
  sp::app::add_log_level_option(app, args.log_level);
  return sp::app::guarded_main("stillpoint-segment", app, argc, argv, [&] { return run(args); });
}
