#pragma once
// The grey image features are extracted from.
#include <opencv2/core.hpp>

namespace sp {

// Grey copy of a BGR image; a single-channel image is returned as it is (shared, not copied).
cv::Mat grey_image(const cv::Mat& image);

}  // namespace sp
