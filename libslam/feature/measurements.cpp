#include "feature/measurements.h"

#include <algorithm>

#include "core/error.h"

namespace sp {

std::size_t DepthMeasurements::matched() const {
  return static_cast<std::size_t>(std::count_if(depth.begin(), depth.end(), [](float z) { return z > 0.0f; }));
}

DepthMeasurements rgbd_measurements(const FeatureSet& features, const cv::Mat& depth_raw, const DepthModel& model) {
  if (depth_raw.type() != CV_16UC1) throw Error("RGB-D measurements need a 16-bit single-channel depth image");
  DepthMeasurements out;
  out.depth.assign(features.size(), DepthMeasurements::kNone);
  out.right_u.assign(features.size(), DepthMeasurements::kNone);
  for (std::size_t i = 0; i < features.size(); ++i) {
    const cv::Point2f& p = features.keypoints[i].pt;
    const int x = cvRound(p.x), y = cvRound(p.y);
    if (x < 0 || y < 0 || x >= depth_raw.cols || y >= depth_raw.rows) continue;
    const double z = model.metres(depth_raw.at<std::uint16_t>(y, x));
    if (!model.valid(z)) continue;
    out.depth[i] = static_cast<float>(z);
    out.right_u[i] = static_cast<float>(model.virtual_right(features.undistorted[i].x(), z));
  }
  return out;
}

}  // namespace sp
