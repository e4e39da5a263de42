#pragma once
// Per-keypoint depth: from a registered depth image (RGB-D) or by stereo matching a rectified pair.
// Both produce the same form, so tracking uses one stereo-style residual for both sensors: the
// depth z and the right-image coordinate u_R = u - bf/z (a virtual right camera for RGB-D).
#include <opencv2/core.hpp>
#include <vector>

#include "camera/depth_model.h"
#include "feature/orb_extractor.h"

namespace sp {

struct DepthMeasurements {
  static constexpr float kNone = -1.0f;
  std::vector<float> depth;    // [m] along the optical axis, kNone when there is no measurement
  std::vector<float> right_u;  // [px] u_R in the rectified/undistorted right image, kNone when none
  std::size_t matched() const;
  bool has(std::size_t i) const { return depth[i] > 0.0f; }
};

// RGB-D: the depth image value at each keypoint's raw pixel (depth is registered to the colour
// image), converted with the depth model; missing (0) or out-of-range depth gives kNone.
DepthMeasurements rgbd_measurements(const FeatureSet& features, const cv::Mat& depth_raw, const DepthModel& model);

}  // namespace sp
