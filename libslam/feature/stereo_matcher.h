#pragma once
// Stereo measurements for a rectified pair (the StereoRig has already rectified raw pairs).
//
// For each left keypoint, right keypoints on the same rows (within row_band * scale of the
// keypoint's level), on neighbouring levels, and inside the disparity range of the valid depths
// are compared by Hamming distance; the best one under max_descriptor_distance is refined by SAD
// over an 11x11 patch at the keypoint's level, searching +-search_px pixels, and a parabola through
// the SAD minimum and its neighbours gives the sub-pixel position. Disparity d gives depth
// z = bf / d. Finally matches whose SAD is above outlier_factor times the median SAD are dropped.
#include <vector>

#include "feature/matcher.h"
#include "feature/measurements.h"

namespace sp {

struct StereoMatchOptions {
  int max_descriptor_distance = (kStrictDistance + kLooseDistance) / 2;
  int patch_half = 5;           // SAD window 11x11
  int search_px = 5;            // SAD search +-5 px at the keypoint's level
  double row_band = 2.0;        // [px at level 0] times the level scale: rows a match may differ by
  double min_depth = 0.1;       // [m]
  double max_depth = 20.0;      // [m]
  double outlier_factor = 2.1;  // SAD above this times the median SAD is an outlier (1.5 x 1.4 median-to-sigma)
};

class StereoMatcher {
 public:
  StereoMatcher(const StereoMatchOptions& options, double bf, const std::vector<double>& scales);
  // left/right: features of the rectified images, extracted with the same extractor (they carry
  // their pyramids).
  DepthMeasurements match(const FeatureSet& left, const FeatureSet& right) const;

 private:
  StereoMatchOptions options_;
  double bf_;
  std::vector<double> scales_;
};

}  // namespace sp
