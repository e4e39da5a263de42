#include "system/dataset_check.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "camera/stereo_rig.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "core/strings.h"
#include "dynamic/yolo_masker.h"
#include "io/frame_source.h"
#include "place/vocabulary_io.h"

namespace sp {

namespace {

constexpr double kFrameRateTolerance = 0.2;  // a dataset whose frame rate is 20 % off camera.fps is named

// The median frame rate of the index [Hz], 0 with fewer than two frames.
double median_frame_rate(const DatasetIndex& index) {
  std::vector<std::int64_t> steps;
  for (std::size_t i = 1; i < index.frames.size(); ++i)
    steps.push_back(index.frames[i].stamp.ns - index.frames[i - 1].stamp.ns);
  if (steps.empty()) return 0.0;
  std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2), steps.end());
  const std::int64_t median = steps[steps.size() / 2];
  return median > 0 ? 1e9 / static_cast<double>(median) : 0.0;
}

std::string describe_sensor(SensorType sensor) {
  switch (sensor) {
    case SensorType::Rgbd:
      return "rgbd (colour + depth)";
    case SensorType::Stereo:
      return "stereo (left + right)";
    case SensorType::Monocular:
      return "monocular (one camera; a SLAM run refuses it: rgbd or stereo needed)";
  }
  return enum_to_string(sensor);
}

}  // namespace

std::string describe_frame_rate(const DatasetIndex& index, double fps) {
  const double measured = median_frame_rate(index);
  if (measured <= 0.0 || std::abs(measured - fps) <= kFrameRateTolerance * fps) return "";
  char text[256];
  std::snprintf(text, sizeof(text),
                "the frames come at %.1f Hz (median interval) but camera.fps is %.1f Hz: a strided or "
                "dropped-frame dataset, or the wrong config? (--realtime paces by the timestamps)",
                measured, fps);
  return text;
}

DatasetIndex open_dataset(const SlamConfig& config, const std::filesystem::path& root,
                          const std::filesystem::path& association_file) {
  IndexOptions index_options;
  index_options.layout = config.dataset.layout;
  index_options.association_max_dt = config.dataset.association_max_dt;
  index_options.on_bad_frame = config.dataset.on_bad_frame;
  index_options.association_file = association_file;
  DatasetIndex index = index_dataset(root, index_options);
  if (index.sensor != config.camera.type) {
    throw ConfigError("camera.type is '" + enum_to_string(config.camera.type) + "' but " + root.string() + " is a " +
                      enum_to_string(index.sensor) + " dataset (" + index.layout + " layout)");
  }
  if (const std::string note = describe_unpaired(index); !note.empty()) spdlog::info("{}: {}", root.string(), note);
  if (const std::string note = describe_association_lists(index); !note.empty()) spdlog::info("{}", note);
  if (const std::string note = describe_frame_rate(index, config.camera.fps); !note.empty()) {
    spdlog::warn("{}: {}", root.string(), note);
  }
  return index;
}

DatasetSummary check_dataset(const SlamConfig& config, const std::filesystem::path& root,
                             const DatasetCheckOptions& options) {
  DatasetIndex index = open_dataset(config, root, options.association_file);
  DatasetSummary summary;
  summary.layout = index.layout;
  summary.root = root;
  summary.sensor = index.sensor;
  summary.problems = index.problems;
  summary.unpaired = index.unpaired.size();
  summary.has_groundtruth = index.groundtruth.has_value();
  summary.groundtruth = index.groundtruth ? index.groundtruth->string() : index.groundtruth_note;
  if (summary.sensor == SensorType::Stereo) {
    const StereoRig rig(config.camera);
    summary.rectifies = rig.needs_rectification();
    summary.rectified_fx = rig.rectified().intrinsics().fx;
    summary.baseline = rig.baseline();
  }
  const FrameSource source(std::move(index), cv::Size(config.camera.width, config.camera.height));
  summary.frames = source.size();
  summary.duration_seconds = source.duration_seconds();
  summary.width = config.camera.width;
  summary.height = config.camera.height;
  FrameReader reader(source, config.dataset.on_bad_frame, options.frames);
  while (reader.next()) ++summary.frames_checked;
  summary.frames_bad = reader.skipped().size();
  summary.problems.insert(summary.problems.end(), reader.skipped().begin(), reader.skipped().end());
  return summary;
}

std::string format_summary(const DatasetSummary& s) {
  std::ostringstream out;
  char duration[32];
  std::snprintf(duration, sizeof(duration), "%.2f", s.duration_seconds);
  out << "dataset:      " << s.root.string() << "\n"
      << "layout:       " << s.layout << "\n"
      << "sensor:       " << describe_sensor(s.sensor) << "\n"
      << "frames:       " << s.frames << (s.sensor == SensorType::Stereo ? " stereo pairs" : "")
      << (s.unpaired ? " (" + std::to_string(s.unpaired) + " colour frames without depth left out)" : "") << "\n"
      << "duration:     " << duration << " s\n"
      << "resolution:   " << s.width << "x" << s.height << "\n";
  if (s.sensor == SensorType::Stereo) {
    char stereo[96];
    std::snprintf(stereo, sizeof(stereo), "fx %.3f px, baseline %.4f m", s.rectified_fx, s.baseline);
    out << "stereo:       " << (s.rectifies ? "raw pair, rectified at start-up: " : "rectified pair: ") << stereo
        << "\n";
  }
  out << "checked:      " << s.frames_checked << " frames decoded, " << s.frames_bad << " bad\n"
      << "ground truth: " << (s.has_groundtruth ? "yes (" + s.groundtruth + ")" : "no (" + s.groundtruth + ")") << "\n";
  if (!s.problems.empty()) {
    out << "problems (" << s.problems.size() << ", skipped):\n";
    for (const std::string& problem : s.problems) out << "  " << problem << "\n";
  }
  return out.str();
}

std::string describe_masking(const DynamicOptions& options) {
  if (!options.enabled || options.source == MaskSource::None) {
    return "masking:      off (dynamic.enabled: false): features on people are used like any other\n";
  }
  std::ostringstream out;
  out << "masking:      " << enum_to_string(options.source) << ", policy " << enum_to_string(options.policy);
  if (options.policy == MaskPolicy::Async) {
    out << " (--sequential: masks " << options.sequential_lag_frames << " frames late, propagation "
        << enum_to_string(options.propagation) << ")";
  }
  out << ", dilation " << options.dilation_px << " px, motion check " << enum_to_string(options.motion_check) << "\n";
  if (options.source == MaskSource::Folder) {
    out << "mask folder:  " << options.mask_folder.value.string() << "\n";
    return out.str();
  }
  const YoloSegMasker model(options);  // throws the run's error when the model does not load
  out << "model:        " << options.model.value.string() << " (loaded: " << model.class_count() << " classes, "
      << (model.has_masks() ? "instance masks" : "boxes only") << ")\n"
      << "input:        " << options.input_width << "x" << options.input_height << " px, confidence "
      << options.confidence << ", NMS IoU " << options.nms_iou << "\n"
      << "classes:      " << join(options.classes) << "\n";
  return out.str();
}

std::string describe_place(const PlaceOptions& options) {
  if (options.vocabulary.empty()) {
    return "place:        off (place.vocabulary is empty): no relocalisation\n";
  }
  const Stopwatch time;
  const Vocabulary vocabulary = load_vocabulary(options.vocabulary.value);
  std::ostringstream out;
  out << "vocabulary:   " << options.vocabulary.value.string() << " ("
      << format_name(detect_vocabulary_format(options.vocabulary.value)) << ", loaded in " << std::fixed
      << std::setprecision(1) << time.milliseconds() << " ms: " << vocabulary.word_count() << " words, k "
      << vocabulary.branching() << ", L " << vocabulary.levels() << ", checksum " << hex64(vocabulary.checksum())
      << ")\n";
  return out.str();
}

std::string describe_loop(const LoopOptions& loop, const PlaceOptions& place) {
  if (!loop.enabled) return "loop closing: off (loop.enabled: false)\n";
  if (place.vocabulary.empty()) return "loop closing: off (it needs place.vocabulary to find revisited places)\n";
  std::ostringstream out;
  out << "loop closing: on, global BA "
      << (loop.global_ba ? "on (" + std::to_string(loop.global_ba_iterations) + " iterations)" : std::string("off"))
      << ", corrections up to " << loop.drift_floor_m << " m + " << loop.max_drift_ratio << " m per m travelled"
      << (loop.merge ? ", map merging on" : ", map merging off (loop.merge: false)") << "\n";
  return out.str();
}

}  // namespace sp
