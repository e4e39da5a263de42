#pragma once
// Which pixels features may not come from. One polarity everywhere: 255 = excluded, 0 = usable.
// The extractor only sees this mask; it never needs to know why a pixel is excluded (a person,
// a car, an image border, a user's region).
#include <opencv2/core.hpp>

namespace sp {

// `mask` (CV_8UC1, non-zero = set) grown by a Euclidean disc of `radius` pixels, in time linear
// in the pixel count whatever the radius (an exact distance transform, not a disc kernel).
cv::Mat dilate_disc(const cv::Mat& mask, int radius);

class ExclusionMask {
 public:
  static constexpr unsigned char kExcluded = 255;
  static constexpr unsigned char kUsable = 0;

  ExclusionMask() = default;
  // `pixels` must be CV_8UC1; any non-zero value counts as excluded (stored as 255).
  explicit ExclusionMask(const cv::Mat& pixels);

  bool empty() const { return pixels_.empty(); }
  const cv::Mat& pixels() const { return pixels_; }
  cv::Size size() const { return pixels_.size(); }
  bool excluded(int x, int y) const { return !pixels_.empty() && pixels_.at<unsigned char>(y, x) == kExcluded; }
  // Fraction of excluded pixels.
  double excluded_fraction() const;
  // The mask grown by `radius` pixels (a Euclidean disc); radius 0 returns a copy.
  ExclusionMask dilated(int radius) const;
  // The mask at another resolution, conservatively: a pixel of the result is excluded when any
  // level-0 pixel it covers is.
  cv::Mat resized_conservative(cv::Size size) const;

 private:
  cv::Mat pixels_;
};

}  // namespace sp
