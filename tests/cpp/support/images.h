#pragma once
// Synthetic test images with a fixed seed.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace sp::testing {

// Blob texture: random discs and rectangles of random grey over smooth noise, lots of corners.
inline cv::Mat textured_image(cv::Size size, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat noise(size.height / 8 + 1, size.width / 8 + 1, CV_8UC1);
  rng.fill(noise, cv::RNG::UNIFORM, 40, 200);
  cv::Mat image;
  cv::resize(noise, image, size, 0, 0, cv::INTER_CUBIC);
  for (int i = 0; i < size.area() / 900; ++i) {
    const cv::Point centre(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const int grey = rng.uniform(0, 256);
    if (rng.uniform(0, 2)) {
      cv::circle(image, centre, rng.uniform(3, 14), cv::Scalar(grey), cv::FILLED, cv::LINE_AA);
    } else {
      const cv::Point corner(centre.x + rng.uniform(4, 24), centre.y + rng.uniform(4, 24));
      cv::rectangle(image, centre, corner, cv::Scalar(grey), cv::FILLED);
    }
  }
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.7);
  return image;
}

}  // namespace sp::testing
