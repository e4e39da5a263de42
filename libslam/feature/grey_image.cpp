#include "feature/grey_image.h"

#include <opencv2/imgproc.hpp>

namespace sp {

cv::Mat grey_image(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

}  // namespace sp
