#pragma once
// Lazy, validated access to the frames of a dataset. Images are read only when a frame is loaded;
// a frame that cannot be read or does not match what the camera expects never reaches the caller:
// load() throws DatasetError naming the file and the list line, and FrameReader applies the
// skip/stop policy to it.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/dataset_index.h"

namespace sp {

struct Frame {
  std::size_t index = 0;  // position in the dataset index
  Timestamp stamp;
  cv::Mat image;  // colour (8UC3, BGR) for RGB-D; left (8UC1 or 8UC3) for stereo; the image (monocular)
  cv::Mat depth;  // RGB-D: raw 16UC1 depth (see DepthModel); empty otherwise
  cv::Mat right;  // stereo: right image, same size and type as `image`; empty otherwise
};

class FrameSource {
 public:
  // expected_size: the camera's resolution; (0, 0) to accept the first frame's size.
  FrameSource(DatasetIndex index, cv::Size expected_size);

  std::size_t size() const { return index_.frames.size(); }
  const DatasetIndex& index() const { return index_; }
  double duration_seconds() const;

  Frame load(std::size_t i) const;

 private:
  cv::Mat read_image(const std::filesystem::path& path, const FrameEntry& entry, const char* role) const;
  void check_size(const cv::Mat& image, const std::filesystem::path& path, const FrameEntry& entry) const;

  DatasetIndex index_;
  mutable cv::Size expected_size_;
};

// Which frames of a dataset a run reads: start, start + stride, start + 2 stride, ... at most
// max_frames of them. A stride above 1 is how fast motion is simulated from a recorded sequence
// (papers' "every Nth frame"): the frames keep their own stamps, so a paced run delivers them at
// 1/stride of the recorded rate.
struct FrameSelection {
  std::size_t start = 0;
  std::size_t max_frames = SIZE_MAX;
  std::size_t stride = 1;
};

// Walks the selected frames in order, applying the bad-frame policy (a bad frame is skipped, not
// replaced: the next frame read is still the next one of the stride).
class FrameReader {
 public:
  FrameReader(const FrameSource& source, BadFramePolicy policy, FrameSelection selection = {});
  // The next good frame, or nullopt at the end. Under `stop`, throws on the first bad frame.
  std::optional<Frame> next();
  const std::vector<std::string>& skipped() const { return skipped_; }

 private:
  const FrameSource& source_;
  BadFramePolicy policy_;
  std::size_t next_;
  std::size_t stride_;
  std::size_t remaining_;
  std::vector<std::string> skipped_;
};

}  // namespace sp
