#include "system/segment_run.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "camera/stereo_rig.h"
#include "core/error.h"
#include "dynamic/dynamic_masker.h"
#include "dynamic/yolo_masker.h"
#include "feature/grey_image.h"
#include "io/frame_source.h"
#include "io/run_record.h"
#include "io/trajectory.h"
#include "system/dataset_check.h"

namespace sp {

namespace {

struct SegmentedFrame {
  std::size_t index = 0;
  std::string image;
  FrameMask mask;
  std::vector<Instance> instances;
};

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

nlohmann::ordered_json entry_json(const SegmentedFrame& e) {
  nlohmann::ordered_json instances = nlohmann::ordered_json::array();
  for (const Instance& in : e.instances) {
    instances.push_back({{"class", in.class_name},
                         {"score", in.score},
                         {"box", {in.box.x, in.box.y, in.box.width, in.box.height}},
                         {"pixels", cv::countNonZero(in.mask)}});
  }
  return {{"index", e.index},
          {"image", e.image},
          {"mask_frame", e.mask.source_frame},
          {"fresh", e.mask.fresh},
          {"segment_ms", e.mask.segment_ms},
          {"propagate_ms", e.mask.propagate_ms},
          {"margin_px", e.mask.margin_px},
          {"masked_area", e.mask.mask.empty() ? 0.0 : e.mask.mask.excluded_fraction()},
          {"instances", std::move(instances)}};
}

void write_mask(const std::filesystem::path& file, const FrameMask& mask, cv::Size size) {
  write_mask_png(file, mask.mask.empty() ? cv::Mat() : mask.mask.pixels(), size);
}

// A float32 array as a NumPy .npy file (format 1.0).
void write_npy(const std::filesystem::path& file, const cv::Mat& array) {
  if (array.depth() != CV_32F || !array.isContinuous())
    throw Error(file.string() + ": expected a continuous float32 array");
  std::string shape;
  for (int d = 0; d < array.dims; ++d)
    shape += std::to_string(array.size[d]) + (array.dims == 1 || d + 1 < array.dims ? ", " : "");
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + shape + "), }";
  constexpr std::size_t kAlign = 64, kPreamble = 10;  // magic (6) + version (2) + header length (2)
  header.append(kAlign - (kPreamble + header.size() + 1) % kAlign, ' ');
  header += '\n';
  std::ofstream out(file, std::ios::binary);
  const auto length = static_cast<std::uint16_t>(header.size());
  out.write("\x93NUMPY\x01\x00", 8);
  out.put(static_cast<char>(length & 0xff));
  out.put(static_cast<char>(length >> 8));
  out << header;
  out.write(reinterpret_cast<const char*>(array.ptr<float>()),
            static_cast<std::streamsize>(array.total() * sizeof(float)));
  if (!out) throw Error(file.string() + ": cannot write");
}

// Single images: each on its own (sync, no propagation), `repeat` times for timing.
std::vector<SegmentedFrame> segment_images(const DynamicOptions& dynamic, const SegmentRunOptions& options,
                                           const std::filesystem::path& masks, std::vector<double>& times) {
  std::unique_ptr<MaskSourceBase> source = make_mask_source(dynamic);
  std::vector<SegmentedFrame> entries;
  for (std::size_t i = 0; i < options.images.size(); ++i) {
    const std::filesystem::path& path = options.images[i];
    const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
    if (image.empty()) throw DatasetError(path.string() + ": missing or not a decodable image");
    Segmentation segmentation;
    for (int r = 0; r < options.repeat; ++r) {
      segmentation = source->segment({i, path, image, {}});
      times.push_back(segmentation.milliseconds);
    }
    if (options.dump_outputs) {
      auto* yolo = dynamic_cast<YoloSegMasker*>(source.get());
      if (!yolo) throw ConfigError("--dump-outputs needs dynamic.source: yolo");
      const std::filesystem::path raw = masks.parent_path() / "raw";
      std::filesystem::create_directories(raw);
      for (const auto& [name, array] : yolo->raw_outputs(image)) {
        write_npy(raw / (path.stem().string() + "." + name + ".npy"), array);
      }
    }
    SegmentedFrame entry{i, path.string(), {}, segmentation.instances};
    entry.mask.mask = ExclusionMask(segmentation.dynamic_mask).dilated(dynamic.dilation_px);
    entry.mask.source_frame = static_cast<long>(i);
    entry.mask.fresh = true;
    entry.mask.segment_ms = segmentation.milliseconds;
    write_mask(masks / (path.stem().string() + ".png"), entry.mask, image.size());
    entries.push_back(std::move(entry));
  }
  return entries;
}

// A dataset, the way a --sequential SLAM run sees it.
std::vector<SegmentedFrame> segment_dataset(const SlamConfig& config, const SegmentRunOptions& options,
                                            const std::filesystem::path& masks, std::vector<double>& times) {
  const FrameSource source(open_dataset(config, options.dataset, {}),
                           cv::Size(config.camera.width, config.camera.height));
  std::optional<StereoRig> rig;
  if (config.camera.type == SensorType::Stereo) rig.emplace(config.camera);
  DynamicMasker masker(config.dynamic, false);
  FrameReader reader(source, config.dataset.on_bad_frame, {0, options.max_frames, 1});
  std::vector<SegmentedFrame> entries;
  while (auto frame = reader.next()) {
    const cv::Mat image = rig ? rig->rectify_left(frame->image) : frame->image;
    const std::filesystem::path& path = source.index().frames[frame->index].primary;
    SegmentedFrame entry{
        frame->index, path.string(), masker.mask_for({frame->index, path, image, {}}, grey_image(image)), {}};
    if (entry.mask.fresh) times.push_back(entry.mask.segment_ms);
    write_mask(masks / (path.stem().string() + ".png"), entry.mask, image.size());
    entries.push_back(std::move(entry));
  }
  return entries;
}

}  // namespace

SegmentRunSummary run_segmentation(const SlamConfig& config, const SegmentRunOptions& options) {
  if (options.out.empty()) throw Error("--out is required (the folder for masks and segmentation.json)");
  if (options.images.empty() == options.dataset.empty()) throw Error("give either --image files or --dataset");
  if (!config.dynamic.enabled || config.dynamic.source == MaskSource::None) {
    throw ConfigError("dynamic.enabled is false or dynamic.source is none: there is nothing to segment with");
  }
  if (std::filesystem::exists(options.out) && !std::filesystem::is_empty(options.out) &&
      !std::filesystem::exists(options.out / "segmentation.json")) {
    throw Error("--out " + options.out.string() +
                " exists and is not an earlier stillpoint-segment output; "
                "give a new folder");
  }
  std::filesystem::path partial = options.out;
  partial += ".partial";
  std::filesystem::remove_all(partial);
  std::filesystem::create_directories(partial / "masks");
  std::vector<double> times;
  std::vector<SegmentedFrame> entries;
  try {
    entries = options.images.empty() ? segment_dataset(config, options, partial / "masks", times)
                                     : segment_images(config.dynamic, options, partial / "masks", times);
  } catch (...) {
    std::filesystem::remove_all(partial);  // nothing half-written stays behind
    throw;
  }
  SegmentRunSummary summary;
  summary.frames = entries.size();
  summary.median_segment_ms = median(times);
  for (const SegmentedFrame& e : entries) summary.segmentations += e.mask.fresh ? 1 : 0;
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  for (const SegmentedFrame& e : entries) frames.push_back(entry_json(e));
  const nlohmann::ordered_json json{{"format", "stillpoint-segmentation"},
                                    {"model", config.dynamic.model.value.string()},
                                    {"input", {config.dynamic.input_width, config.dynamic.input_height}},
                                    {"policy", enum_to_string(config.dynamic.policy)},
                                    {"median_segment_ms", summary.median_segment_ms},
                                    {"segment_ms", times},
                                    {"frames", std::move(frames)}};
  write_file_atomically(partial / "segmentation.json", json.dump(1) + "\n");
  std::filesystem::remove_all(options.out);
  std::filesystem::rename(partial, options.out);
  return summary;
}

}  // namespace sp
