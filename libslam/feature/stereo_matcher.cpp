#include "feature/stereo_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace sp {

namespace {

struct Candidate {
  std::size_t left;
  double right_u;  // [px, level 0] refined
  int sad;
};

// Sum of absolute differences between the left patch centred at (xl, y) and the right patch
// centred at (xr, y), on one pyramid level.
int patch_sad(const cv::Mat& left, const cv::Mat& right, int xl, int xr, int y, int half) {
  int sum = 0;
  for (int dy = -half; dy <= half; ++dy) {
    const unsigned char* a = left.ptr<unsigned char>(y + dy) + xl;
    const unsigned char* b = right.ptr<unsigned char>(y + dy) + xr;
    for (int dx = -half; dx <= half; ++dx) sum += std::abs(static_cast<int>(a[dx]) - static_cast<int>(b[dx]));
  }
  return sum;
}

}  // namespace

StereoMatcher::StereoMatcher(const StereoMatchOptions& options, double bf, const std::vector<double>& scales)
    : options_(options), bf_(bf), scales_(scales) {
  if (!(bf > 0.0)) throw Error("stereo matching needs bf = fx * baseline > 0");
  if (!(options.min_depth > 0.0) || !(options.max_depth > options.min_depth)) {
    throw Error("stereo matching needs 0 < min_depth < max_depth");
  }
}

DepthMeasurements StereoMatcher::match(const FeatureSet& left, const FeatureSet& right) const {
  DepthMeasurements out;
  out.depth.assign(left.size(), DepthMeasurements::kNone);
  out.right_u.assign(left.size(), DepthMeasurements::kNone);
  if (left.pyramid.empty() || right.pyramid.empty()) throw Error("stereo matching needs the features' pyramids");
  const int rows = left.pyramid[0].rows;
  // Right keypoints indexed by every image row their band covers.
  std::vector<std::vector<int>> by_row(static_cast<std::size_t>(rows));
  for (std::size_t j = 0; j < right.size(); ++j) {
    const cv::KeyPoint& k = right.keypoints[j];
    const double band = options_.row_band * scales_[static_cast<std::size_t>(k.octave)];
    const int lo = std::max(0, static_cast<int>(std::floor(k.pt.y - band)));
    const int hi = std::min(rows - 1, static_cast<int>(std::ceil(k.pt.y + band)));
    for (int y = lo; y <= hi; ++y) by_row[static_cast<std::size_t>(y)].push_back(static_cast<int>(j));
  }
  const double min_disparity = bf_ / options_.max_depth, max_disparity = bf_ / options_.min_depth;
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < left.size(); ++i) {
    const cv::KeyPoint& k = left.keypoints[i];
    const int row = std::clamp(cvRound(k.pt.y), 0, rows - 1);
    int best = std::numeric_limits<int>::max(), best_j = -1;
    for (int j : by_row[static_cast<std::size_t>(row)]) {
      const cv::KeyPoint& r = right.keypoints[static_cast<std::size_t>(j)];
      if (std::abs(r.octave - k.octave) > 1) continue;
      const double disparity = k.pt.x - r.pt.x;
      if (disparity < min_disparity || disparity > max_disparity) continue;
      const int d = descriptor_distance(left.descriptors.ptr(static_cast<int>(i)), right.descriptors.ptr(j));
      if (d < best) {
        best = d;
        best_j = j;
      }
    }
    if (best_j < 0 || best > options_.max_descriptor_distance) continue;
    // SAD refinement on the left keypoint's level.
    const double scale = scales_[static_cast<std::size_t>(k.octave)];
    const cv::Mat& left_level = left.pyramid[static_cast<std::size_t>(k.octave)];
    const cv::Mat& right_level = right.pyramid[static_cast<std::size_t>(k.octave)];
    const int xl = cvRound(k.pt.x / scale), y = cvRound(k.pt.y / scale);
    const int xr0 = cvRound(right.keypoints[static_cast<std::size_t>(best_j)].pt.x / scale);
    const int half = options_.patch_half, search = options_.search_px;
    if (y - half < 0 || y + half >= left_level.rows || xl - half < 0 || xl + half >= left_level.cols ||
        xr0 - search - half - 1 < 0 || xr0 + search + half + 1 >= right_level.cols) {
      continue;
    }
    std::vector<int> sad(static_cast<std::size_t>(2 * search + 3));
    for (int offset = -search - 1; offset <= search + 1; ++offset) {
      sad[static_cast<std::size_t>(offset + search + 1)] =
          patch_sad(left_level, right_level, xl, xr0 + offset, y, half);
    }
    const auto minimum = std::min_element(sad.begin() + 1, sad.end() - 1);
    const std::size_t m = static_cast<std::size_t>(minimum - sad.begin());
    const double before = sad[m - 1], at = sad[m], after = sad[m + 1];
    const double curvature = before - 2.0 * at + after;
    if (curvature <= 0.0) continue;
    const double delta = 0.5 * (before - after) / curvature;
    if (delta < -1.0 || delta > 1.0) continue;
    const double right_u = (xr0 + static_cast<double>(m) - search - 1 + delta) * scale;
    const double disparity = k.pt.x - right_u;
    if (disparity < min_disparity || disparity > max_disparity) continue;
    candidates.push_back({i, right_u, *minimum});
  }
  if (candidates.empty()) return out;
  std::vector<int> sads;
  sads.reserve(candidates.size());
  for (const Candidate& c : candidates) sads.push_back(c.sad);
  std::nth_element(sads.begin(), sads.begin() + sads.size() / 2, sads.end());
  const double threshold = options_.outlier_factor * sads[sads.size() / 2];
  for (const Candidate& c : candidates) {
    if (c.sad > threshold) continue;
    const double disparity = left.keypoints[c.left].pt.x - c.right_u;
    out.depth[c.left] = static_cast<float>(bf_ / disparity);
    out.right_u[c.left] = static_cast<float>(c.right_u);
  }
  return out;
}

}  // namespace sp
