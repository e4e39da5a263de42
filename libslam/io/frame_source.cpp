#include "io/frame_source.h"

#include <spdlog/spdlog.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace sp {

namespace {
std::string size_text(const cv::Size& size) { return std::to_string(size.width) + "x" + std::to_string(size.height); }
}  // namespace

FrameSource::FrameSource(DatasetIndex index, cv::Size expected_size)
    : index_(std::move(index)), expected_size_(expected_size) {}

double FrameSource::duration_seconds() const {
  if (index_.frames.size() < 2) return 0.0;
  return static_cast<double>(index_.frames.back().stamp.ns - index_.frames.front().stamp.ns) * 1e-9;
}

cv::Mat FrameSource::read_image(const std::filesystem::path& path, const FrameEntry& entry, const char* role) const {
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    throw DatasetError(path.string() + " (" + role + ", listed at " + entry.origin +
                       "): cannot be decoded as an image (corrupt or not an image file)");
  }
  return image;
}

void FrameSource::check_size(const cv::Mat& image, const std::filesystem::path& path, const FrameEntry& entry) const {
  if (expected_size_.area() == 0) expected_size_ = image.size();
  if (image.size() != expected_size_) {
    throw DatasetError(path.string() + " (listed at " + entry.origin + "): image is " + size_text(image.size()) +
                       ", expected " + size_text(expected_size_));
  }
}

Frame FrameSource::load(std::size_t i) const {
  const FrameEntry& entry = index_.frames.at(i);
  Frame frame;
  frame.index = i;
  frame.stamp = entry.stamp;
  cv::Mat primary = read_image(entry.primary, entry, primary_role(index_.sensor));
  if (primary.depth() != CV_8U || (primary.channels() != 1 && primary.channels() != 3 && primary.channels() != 4)) {
    throw DatasetError(entry.primary.string() + " (listed at " + entry.origin +
                       "): expected an 8-bit grey or colour image");
  }
  if (primary.channels() == 4) cv::cvtColor(primary, primary, cv::COLOR_BGRA2BGR);
  check_size(primary, entry.primary, entry);
  frame.image = primary;
  if (index_.sensor == SensorType::Monocular) return frame;
  cv::Mat secondary = read_image(entry.secondary, entry, secondary_role(index_.sensor));
  check_size(secondary, entry.secondary, entry);
  if (index_.sensor == SensorType::Rgbd) {
    if (secondary.type() != CV_16UC1) {
      throw DatasetError(entry.secondary.string() + " (depth, listed at " + entry.origin +
                         "): expected a 16-bit single-channel depth image, got " +
                         std::to_string(8 * secondary.elemSize1()) + "-bit with " +
                         std::to_string(secondary.channels()) + " channel(s)");
    }
    if (primary.channels() == 1) {
      throw DatasetError(entry.primary.string() + " (listed at " + entry.origin +
                         "): expected a colour image for RGB-D, got a grey one");
    }
    frame.depth = secondary;
  } else {
    if (secondary.type() != primary.type()) {
      throw DatasetError(entry.secondary.string() + " (right, listed at " + entry.origin +
                         "): its pixel type differs from the left image's");
    }
    frame.right = secondary;
  }
  return frame;
}

FrameReader::FrameReader(const FrameSource& source, BadFramePolicy policy, FrameSelection selection)
    : source_(source),
      policy_(policy),
      next_(selection.start),
      stride_(selection.stride),
      remaining_(selection.max_frames) {
  if (selection.stride == 0) throw DatasetError("frame stride must be at least 1, got 0");
  if (selection.start >= source.size()) {
    throw DatasetError("start frame " + std::to_string(selection.start) + " is past the end of " +
                       source.index().root.string() + ": it has " + std::to_string(source.size()) + " frames (0 to " +
                       std::to_string(source.size() - 1) + ")");
  }
}

std::optional<Frame> FrameReader::next() {
  while (remaining_ > 0 && next_ < source_.size()) {
    const std::size_t i = next_;
    next_ = stride_ > source_.size() - i ? source_.size() : i + stride_;
    --remaining_;
    try {
      return source_.load(i);
    } catch (const DatasetError& e) {
      if (policy_ == BadFramePolicy::Stop) throw;
      spdlog::warn("skipped frame {}: {}", i, e.what());
      skipped_.emplace_back(e.what());
    }
  }
  return std::nullopt;
}

}  // namespace sp
