#pragma once
// The index of a dataset folder: which frames exist, with their timestamps and files. Every layout
// (TUM RGB-D, EuRoC ASL, KITTI odometry, our own) is reduced to this one form by a layout-specific
// function; FrameSource (io/frame_source.h) does the lazy loading and validation for all of them.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "camera/camera_options.h"
#include "core/timestamp.h"
#include "io/dataset_options.h"

namespace sp {

struct FrameEntry {
  Timestamp stamp;
  std::filesystem::path primary;    // colour image (RGB-D) or left image (stereo)
  std::filesystem::path secondary;  // depth image (RGB-D) or right image (stereo); empty: monocular
  std::string origin;               // where the frame was listed, e.g. "rgb.txt:14"
};

struct DatasetIndex {
  std::string layout;  // "tum", "euroc", "kitti", "stillpoint"
  std::filesystem::path root;
  SensorType sensor = SensorType::Rgbd;
  std::vector<FrameEntry> frames;
  std::optional<std::filesystem::path> groundtruth;  // a trajectory file, when the dataset has one
  std::string groundtruth_note;                      // why there is none, when it is missing
  // Problems found while indexing ("file:line: what"), each dropping one frame. Under the stop
  // policy the first one is thrown instead.
  std::vector<std::string> problems;
  // TUM: colour frames left out because no depth image pairs with them (as TUM's associate.py
  // does; not problems: every TUM sequence has some), in stream order.
  std::vector<FrameEntry> unpaired;
  // TUM without an association file: association lists found in the folder (not used).
  std::vector<std::filesystem::path> association_lists;
};

// One line about the unpaired colour frames (how many, the first few stamps), empty when none.
std::string describe_unpaired(const DatasetIndex& index);
// One line about an association list in the folder that --association would use, empty when none.
std::string describe_association_lists(const DatasetIndex& index);

struct IndexOptions {
  DatasetLayout layout = DatasetLayout::Auto;
  double association_max_dt = 0.02;
  BadFramePolicy on_bad_frame = BadFramePolicy::Stop;
  std::filesystem::path association_file;  // TUM: use this `t rgb t depth` list instead of matching
};

// Detects the layout (unless given) and indexes the folder. Throws DatasetError when the folder is
// not a dataset of the requested/any known layout, or (stop policy) on the first bad entry.
DatasetIndex index_dataset(const std::filesystem::path& root, const IndexOptions& options);

DatasetLayout detect_layout(const std::filesystem::path& root);

// TUM association: pairs each rgb stamp with at most one depth stamp and vice versa, greedily by
// smallest |dt| (as the TUM benchmark's associate.py), keeping pairs with |dt| <= max_dt.
// Returns index pairs (rgb, depth) sorted by rgb index.
std::vector<std::pair<std::size_t, std::size_t>> associate_stamps(const std::vector<Timestamp>& a,
                                                                  const std::vector<Timestamp>& b,
                                                                  double max_dt_seconds);

}  // namespace sp
