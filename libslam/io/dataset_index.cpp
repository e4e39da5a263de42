#include "io/dataset_index.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "io/stillpoint_manifest.h"
#include "io/text_table.h"
#include "io/yaml_options.h"

namespace sp {

namespace fs = std::filesystem;

namespace {

// Applies the bad-frame policy to indexing problems: stop throws the first, skip records them all.
class ProblemSink {
 public:
  ProblemSink(BadFramePolicy policy, std::vector<std::string>& out) : policy_(policy), out_(out) {}
  void report(const std::string& message) {
    if (policy_ == BadFramePolicy::Stop) throw DatasetError(message);
    out_.push_back(message);
  }

 private:
  BadFramePolicy policy_;
  std::vector<std::string>& out_;
};

std::string relative_name(const fs::path& path, const fs::path& root) { return path.lexically_relative(root).string(); }

// Keeps the items whose stamps strictly increase; reports each one that breaks the order.
template <class Item>
void keep_increasing(std::vector<Item>& items, ProblemSink& sink) {
  std::vector<Item> kept;
  kept.reserve(items.size());
  for (Item& item : items) {
    if (!kept.empty() && !(kept.back().stamp < item.stamp)) {
      const bool duplicate = kept.back().stamp == item.stamp;
      sink.report(item.origin + ": timestamp " + format_seconds(item.stamp) +
                  (duplicate ? " is a duplicate of the one at " : " is earlier than the one at ") + kept.back().origin +
                  " (timestamps must increase)");
      continue;
    }
    kept.push_back(std::move(item));
  }
  items = std::move(kept);
}

// Drops entries whose files do not exist, and entries that break strictly increasing time.
void validate_entries(DatasetIndex& index, ProblemSink& sink) {
  std::vector<FrameEntry> kept;
  kept.reserve(index.frames.size());
  const bool paired = index.sensor != SensorType::Monocular;
  for (FrameEntry& entry : index.frames) {
    if (!fs::is_regular_file(entry.primary)) {
      sink.report(entry.origin + ": " + primary_role(index.sensor) + " image " + entry.primary.string() +
                  " does not exist");
      continue;
    }
    if (paired && !fs::is_regular_file(entry.secondary)) {
      sink.report(entry.origin + ": " + secondary_role(index.sensor) + " image " + entry.secondary.string() +
                  " does not exist");
      continue;
    }
    kept.push_back(std::move(entry));
  }
  index.frames = std::move(kept);
  keep_increasing(index.frames, sink);
}

struct StampedFile {
  Timestamp stamp;
  fs::path path;
  std::string origin;
};

// A TUM list: "timestamp path" per line, '#' comments.
std::vector<StampedFile> read_tum_list(const fs::path& file, const fs::path& root, ProblemSink& sink) {
  std::vector<StampedFile> out;
  for (const TextRow& row : read_text_table(file, ' ')) {
    const std::string origin = relative_name(file, root) + ":" + std::to_string(row.line);
    if (row.fields.size() != 2) {
      sink.report(origin + ": expected 'timestamp filename', got " + std::to_string(row.fields.size()) + " fields");
      continue;
    }
    const auto stamp = parse_seconds(row.fields[0]);
    if (!stamp) {
      sink.report(origin + ": '" + row.fields[0] + "' is not a timestamp in seconds");
      continue;
    }
    out.push_back({*stamp, root / row.fields[1], origin});
  }
  keep_increasing(out, sink);
  return out;
}

// Association lists that TUM tools and sequence packages leave in the folder.
constexpr const char* kAssociationLists[] = {"associations.txt", "rgbd_assoc.txt", "assoc.txt"};
constexpr std::size_t kUnpairedShown = 5;  // unpaired stamps named in the summary line

// A TUM RGB-D folder: rgb.txt + depth.txt, associated by time (or by an association file).
// Colour frames without a depth partner within association_max_dt are left out, as TUM's
// associate.py does, and listed in `unpaired`. depth.txt may list files that do not exist as long
// as nothing pairs with them (only paired files are checked).
DatasetIndex index_tum(const fs::path& root, const IndexOptions& options, ProblemSink& sink) {
  DatasetIndex index;
  index.layout = "tum";
  index.sensor = SensorType::Rgbd;
  if (!options.association_file.empty()) {
    for (const TextRow& row : read_text_table(options.association_file, ' ')) {
      const std::string origin = options.association_file.filename().string() + ":" + std::to_string(row.line);
      const auto stamp = row.fields.size() == 4 ? parse_seconds(row.fields[0]) : std::nullopt;
      if (!stamp || !parse_seconds(row.fields[2])) {
        sink.report(origin + ": expected 't_rgb rgb_file t_depth depth_file'");
        continue;
      }
      index.frames.push_back({*stamp, root / row.fields[1], root / row.fields[3], origin});
    }
  } else {
    const std::vector<StampedFile> rgb = read_tum_list(root / "rgb.txt", root, sink);
    const std::vector<StampedFile> depth = read_tum_list(root / "depth.txt", root, sink);
    std::vector<Timestamp> rgb_stamps, depth_stamps;
    for (const auto& item : rgb) rgb_stamps.push_back(item.stamp);
    for (const auto& item : depth) depth_stamps.push_back(item.stamp);
    const auto pairs = associate_stamps(rgb_stamps, depth_stamps, options.association_max_dt);
    std::vector<bool> paired(rgb.size(), false);
    for (const auto& [i, j] : pairs) {
      paired[i] = true;
      index.frames.push_back({rgb[i].stamp, rgb[i].path, depth[j].path, rgb[i].origin});
    }
    for (std::size_t i = 0; i < rgb.size(); ++i) {
      if (!paired[i]) index.unpaired.push_back({rgb[i].stamp, rgb[i].path, {}, rgb[i].origin});
    }
    for (const char* name : kAssociationLists) {
      if (fs::is_regular_file(root / name)) index.association_lists.push_back(root / name);
    }
  }
  if (fs::is_regular_file(root / "groundtruth.txt")) {
    index.groundtruth = root / "groundtruth.txt";
  } else {
    index.groundtruth_note = "no groundtruth.txt";
  }
  return index;
}

// EuRoC / ASL: mav0/cam0/data.csv and mav0/cam1/data.csv ("timestamp_ns,filename"), pairs by equal stamp.
DatasetIndex index_euroc(const fs::path& root, ProblemSink& sink) {
  const fs::path mav0 = fs::is_directory(root / "mav0") ? root / "mav0" : root;
  DatasetIndex index;
  index.layout = "euroc";
  index.sensor = SensorType::Stereo;
  auto read_camera = [&](const char* camera) {
    std::vector<StampedFile> out;
    const fs::path csv = mav0 / camera / "data.csv";
    for (const TextRow& row : read_text_table(csv, ',')) {
      const std::string origin = relative_name(csv, root) + ":" + std::to_string(row.line);
      const auto stamp = row.fields.size() == 2 ? parse_nanoseconds(row.fields[0]) : std::nullopt;
      if (!stamp) {
        sink.report(origin + ": expected 'timestamp_ns,filename'");
        continue;
      }
      out.push_back({*stamp, mav0 / camera / "data" / row.fields[1], origin});
    }
    keep_increasing(out, sink);
    return out;
  };
  const std::vector<StampedFile> left = read_camera("cam0");
  const std::vector<StampedFile> right = read_camera("cam1");
  for (const StampedFile& l : left) {
    const auto match =
        std::find_if(right.begin(), right.end(), [&](const StampedFile& r) { return r.stamp == l.stamp; });
    if (match == right.end()) {
      sink.report(l.origin + ": no cam1 (right) image with timestamp " + std::to_string(l.stamp.ns) + " ns in " +
                  relative_name(mav0 / "cam1" / "data.csv", root));
      continue;
    }
    index.frames.push_back({l.stamp, l.path, match->path, l.origin});
  }
  const fs::path gt = mav0 / "state_groundtruth_estimate0" / "data.csv";
  if (fs::is_regular_file(gt)) {
    index.groundtruth = gt;
  } else {
    index.groundtruth_note = "no " + relative_name(gt, root);
  }
  return index;
}

// KITTI odometry: times.txt (seconds), image_0/NNNNNN.png (left), image_1/NNNNNN.png (right).
DatasetIndex index_kitti(const fs::path& root, ProblemSink& sink) {
  DatasetIndex index;
  index.layout = "kitti";
  index.sensor = SensorType::Stereo;
  std::size_t frame = 0;
  for (const TextRow& row : read_text_table(root / "times.txt", ' ')) {
    const std::string origin = "times.txt:" + std::to_string(row.line);
    char name[32];
    std::snprintf(name, sizeof(name), "%06zu.png", frame++);
    char* end = nullptr;
    const double seconds = row.fields.size() == 1 ? std::strtod(row.fields[0].c_str(), &end) : NAN;
    if (!end || *end != '\0' || !std::isfinite(seconds) || seconds < 0) {
      sink.report(origin + ": expected one time in seconds");
      continue;
    }
    index.frames.push_back(
        {Timestamp::from_seconds(seconds), root / "image_0" / name, root / "image_1" / name, origin});
  }
  index.groundtruth_note = "KITTI keeps poses outside the sequence folder (poses/NN.txt)";
  return index;
}

// Our own layout (docs/formats.md): dataset.yaml + a frame list "timestamp primary secondary"
// ("timestamp image" for a monocular dataset).
DatasetIndex index_stillpoint(const fs::path& root, ProblemSink& sink) {
  const StillpointManifest manifest = read_options_file<StillpointManifest>(root / kStillpointManifest);
  DatasetIndex index;
  index.layout = "stillpoint";
  index.sensor = manifest.sensor;
  const bool monocular = manifest.sensor == SensorType::Monocular;
  const std::size_t fields = monocular ? 2 : 3;
  const fs::path list = root / manifest.frames;
  for (const TextRow& row : read_text_table(list, ' ')) {
    const std::string origin = relative_name(list, root) + ":" + std::to_string(row.line);
    const auto stamp = row.fields.size() == fields ? parse_seconds(row.fields[0]) : std::nullopt;
    if (!stamp) {
      sink.report(origin + (monocular ? ": expected 'timestamp image_file' (a monocular dataset)"
                                      : ": expected 'timestamp primary_file secondary_file'"));
      continue;
    }
    index.frames.push_back({*stamp, root / row.fields[1], monocular ? fs::path() : root / row.fields[2], origin});
  }
  if (!manifest.groundtruth.empty() && fs::is_regular_file(root / manifest.groundtruth)) {
    index.groundtruth = root / manifest.groundtruth;
  } else {
    index.groundtruth_note =
        manifest.groundtruth.empty() ? "none listed in dataset.yaml" : "missing " + manifest.groundtruth;
  }
  return index;
}

}  // namespace

namespace {

struct LayoutMarker {
  DatasetLayout layout;
  const char* description;  // what identifies a folder of this layout
  bool (*present)(const fs::path& root);
};

const std::vector<LayoutMarker>& layout_markers() {
  static const std::vector<LayoutMarker> markers{
      {DatasetLayout::Stillpoint, "dataset.yaml",
       [](const fs::path& root) { return fs::is_regular_file(root / kStillpointManifest); }},
      {DatasetLayout::Tum, "rgb.txt + depth.txt",
       [](const fs::path& root) {
         return fs::is_regular_file(root / "rgb.txt") && fs::is_regular_file(root / "depth.txt");
       }},
      {DatasetLayout::Euroc, "mav0/cam0/data.csv",
       [](const fs::path& root) {
         return fs::is_regular_file(root / "mav0" / "cam0" / "data.csv") ||
                fs::is_regular_file(root / "cam0" / "data.csv");
       }},
      {DatasetLayout::Kitti, "times.txt + image_0/",
       [](const fs::path& root) {
         return fs::is_regular_file(root / "times.txt") && fs::is_directory(root / "image_0");
       }},
  };
  return markers;
}

std::string known_layouts() {
  std::string out;
  for (const LayoutMarker& marker : layout_markers()) {
    out += (out.empty() ? "" : ", ") + std::string(marker.description) + " (" + enum_to_string(marker.layout) + ")";
  }
  return out;
}

}  // namespace

DatasetLayout detect_layout(const fs::path& root) {
  for (const LayoutMarker& marker : layout_markers()) {
    if (marker.present(root)) return marker.layout;
  }
  throw DatasetError(root.string() + ": not a dataset folder of a known layout; looked for " + known_layouts());
}

// A layout named in the config must be the folder's: say so plainly rather than fail on a file.
void require_layout(const fs::path& root, DatasetLayout layout) {
  for (const LayoutMarker& marker : layout_markers()) {
    if (marker.layout != layout || marker.present(root)) continue;
    std::string detected;
    try {
      detected = "; it looks like a " + enum_to_string(detect_layout(root)) +
                 " dataset (set dataset.layout: auto or use a config for that layout)";
    } catch (const DatasetError&) {
      detected = "; it is not a dataset folder of any known layout (" + known_layouts() + ")";
    }
    throw DatasetError(root.string() + ": dataset.layout is '" + enum_to_string(layout) + "' but the folder has no " +
                       marker.description + detected);
  }
}

DatasetIndex index_dataset(const fs::path& root, const IndexOptions& options) {
  if (!fs::is_directory(root)) throw DatasetError(root.string() + ": no such dataset folder");
  if (options.layout != DatasetLayout::Auto) require_layout(root, options.layout);
  const DatasetLayout layout = options.layout == DatasetLayout::Auto ? detect_layout(root) : options.layout;
  DatasetIndex index;
  std::vector<std::string> problems;
  ProblemSink sink(options.on_bad_frame, problems);
  switch (layout) {
    case DatasetLayout::Tum:
      index = index_tum(root, options, sink);
      break;
    case DatasetLayout::Euroc:
      index = index_euroc(root, sink);
      break;
    case DatasetLayout::Kitti:
      index = index_kitti(root, sink);
      break;
    case DatasetLayout::Stillpoint:
      index = index_stillpoint(root, sink);
      break;
    case DatasetLayout::Auto:
      break;
  }
  index.root = root;
  validate_entries(index, sink);
  index.problems.insert(index.problems.begin(), problems.begin(), problems.end());
  if (index.frames.empty()) {
    const std::string why = !problems.empty()         ? " (first problem: " + problems.front() + ")"
                            : !index.unpaired.empty() ? " (" + describe_unpaired(index) + ")"
                                                      : "";
    throw DatasetError(root.string() + ": the " + index.layout + " dataset has no usable frames" + why);
  }
  return index;
}

std::string describe_unpaired(const DatasetIndex& index) {
  if (index.unpaired.empty()) return "";
  std::string stamps;
  for (std::size_t i = 0; i < std::min(kUnpairedShown, index.unpaired.size()); ++i) {
    stamps += (i ? ", " : "") + format_seconds(index.unpaired[i].stamp);
  }
  if (index.unpaired.size() > kUnpairedShown) stamps += ", ...";
  const std::size_t total = index.unpaired.size() + index.frames.size();
  return std::to_string(index.unpaired.size()) + " of " + std::to_string(total) +
         " colour frames have no depth image within dataset.association_max_dt and are left out, as TUM's "
         "associate.py does (rgb stamps " +
         stamps + ")";
}

std::string describe_association_lists(const DatasetIndex& index) {
  if (index.association_lists.empty()) return "";
  std::string names;
  for (const fs::path& list : index.association_lists) names += (names.empty() ? "" : ", ") + list.filename().string();
  return index.root.string() + " holds an association list (" + names +
         "); this run pairs rgb.txt and depth.txt by time instead. To use the list: --association " +
         index.association_lists.front().string();
}

std::vector<std::pair<std::size_t, std::size_t>> associate_stamps(const std::vector<Timestamp>& a,
                                                                  const std::vector<Timestamp>& b,
                                                                  double max_dt_seconds) {
  const std::int64_t max_dt = static_cast<std::int64_t>(std::llround(max_dt_seconds * 1e9));
  struct Candidate {
    std::int64_t dt;
    std::size_t i, j;
  };
  std::vector<Candidate> candidates;
  std::size_t start = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    while (start < b.size() && b[start].ns < a[i].ns - max_dt) ++start;
    for (std::size_t j = start; j < b.size() && b[j].ns <= a[i].ns + max_dt; ++j) {
      candidates.push_back({std::llabs(a[i].ns - b[j].ns), i, j});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& x, const Candidate& y) { return x.dt < y.dt; });
  std::vector<bool> used_a(a.size(), false), used_b(b.size(), false);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const Candidate& c : candidates) {
    if (used_a[c.i] || used_b[c.j]) continue;
    used_a[c.i] = used_b[c.j] = true;
    pairs.emplace_back(c.i, c.j);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace sp
