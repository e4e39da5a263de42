#include "feature/exclusion_mask.h"

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace sp {

ExclusionMask::ExclusionMask(const cv::Mat& pixels) {
  if (pixels.empty()) return;
  if (pixels.type() != CV_8UC1) throw Error("an exclusion mask must be an 8-bit single-channel image");
  cv::compare(pixels, kUsable, pixels_, cv::CMP_NE);  // 255 where non-zero
}

double ExclusionMask::excluded_fraction() const {
  return pixels_.empty() ? 0.0 : static_cast<double>(cv::countNonZero(pixels_)) / pixels_.total();
}

ExclusionMask ExclusionMask::dilated(int radius) const {
  ExclusionMask out;
  if (pixels_.empty()) return out;
  if (radius <= 0) {
    out.pixels_ = pixels_.clone();
    return out;
  }
  out.pixels_ = dilate_disc(pixels_, radius);
  return out;
}

cv::Mat dilate_disc(const cv::Mat& mask, int radius) {
  if (radius <= 0 || mask.empty()) return mask.clone();
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
  const cv::Rect box = cv::boundingRect(mask);
  if (box.area() == 0) return out;
  // Only the set pixels' bounding box grown by the radius can change.
  const cv::Rect region = cv::Rect(box.x - radius, box.y - radius, box.width + 2 * radius, box.height + 2 * radius) &
                          cv::Rect(0, 0, mask.cols, mask.rows);
  cv::Mat outside, distance;
  cv::compare(mask(region), 0, outside, cv::CMP_EQ);  // distance to the nearest set pixel
  cv::distanceTransform(outside, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  cv::Mat grown;
  cv::compare(distance, static_cast<double>(radius) + 1e-3, grown, cv::CMP_LE);
  grown.copyTo(out(region));
  return out;
}

cv::Mat ExclusionMask::resized_conservative(cv::Size size) const {
  if (pixels_.empty()) return {};
  if (size == pixels_.size()) return pixels_.clone();
  // Grow by the footprint of one target pixel, then sample: every covered source pixel counts.
  const int grow = static_cast<int>(std::ceil(static_cast<double>(pixels_.cols) / size.width));
  cv::Mat grown;
  cv::dilate(pixels_, grown, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * grow + 1, 2 * grow + 1)));
  cv::Mat out;
  cv::resize(grown, out, size, 0, 0, cv::INTER_NEAREST);
  return out;
}

}  // namespace sp
