#include "feature/matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sp {

namespace {

struct Nearest {
  int index = -1;
  int best = std::numeric_limits<int>::max();
  int second = std::numeric_limits<int>::max();
};

Nearest nearest(const unsigned char* descriptor, const cv::Mat& train) {
  Nearest out;
  for (int j = 0; j < train.rows; ++j) {
    const int d = descriptor_distance(descriptor, train.ptr(j));
    if (d < out.best) {
      out.second = out.best;
      out.best = d;
      out.index = j;
    } else if (d < out.second) {
      out.second = d;
    }
  }
  return out;
}

// Keeps, for every train index, only the match with the smallest distance.
std::vector<Match> unique_train(std::vector<Match> matches) {
  std::sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) {
    return a.train < b.train ||
           (a.train == b.train && (a.distance < b.distance || (a.distance == b.distance && a.query < b.query)));
  });
  std::vector<Match> out;
  for (const Match& m : matches) {
    if (out.empty() || out.back().train != m.train) out.push_back(m);
  }
  std::sort(out.begin(), out.end(), [](const Match& a, const Match& b) { return a.query < b.query; });
  return out;
}

}  // namespace

std::vector<Match> match_cross_check(const cv::Mat& query, const cv::Mat& train, int max_distance) {
  std::vector<int> back(static_cast<std::size_t>(train.rows), -1);
  for (int j = 0; j < train.rows; ++j) back[j] = nearest(train.ptr(j), query).index;
  std::vector<Match> out;
  for (int i = 0; i < query.rows; ++i) {
    const Nearest n = nearest(query.ptr(i), train);
    if (n.index >= 0 && n.best <= max_distance && back[n.index] == i) out.push_back({i, n.index, n.best});
  }
  return out;
}

std::vector<Match> match_ratio(const cv::Mat& query, const cv::Mat& train, double ratio, int max_distance) {
  std::vector<Match> out;
  for (int i = 0; i < query.rows; ++i) {
    const Nearest n = nearest(query.ptr(i), train);
    if (n.index >= 0 && n.best <= max_distance && n.best < ratio * n.second) out.push_back({i, n.index, n.best});
  }
  return unique_train(std::move(out));
}

std::vector<Match> filter_by_rotation(const std::vector<Match>& matches, const std::vector<cv::KeyPoint>& query,
                                      const std::vector<cv::KeyPoint>& train, int bins, int keep) {
  std::vector<float> rotations;
  rotations.reserve(matches.size());
  for (const Match& m : matches) rotations.push_back(train[m.train].angle - query[m.query].angle);
  return filter_by_rotation(matches, rotations, bins, keep);
}

std::vector<Match> filter_by_rotation(const std::vector<Match>& matches, const std::vector<float>& rotations, int bins,
                                      int keep) {
  std::vector<std::vector<std::size_t>> histogram(static_cast<std::size_t>(bins));
  for (std::size_t m = 0; m < matches.size(); ++m) {
    const float rotation = std::fmod(std::fmod(rotations[m], 360.0f) + 360.0f, 360.0f);
    const int bin = std::min(bins - 1, static_cast<int>(rotation * bins / 360.0f));
    histogram[bin].push_back(m);
  }
  std::vector<int> order(static_cast<std::size_t>(bins));
  for (int b = 0; b < bins; ++b) order[b] = b;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return histogram[a].size() > histogram[b].size(); });
  std::vector<bool> kept(matches.size(), false);
  for (int k = 0; k < std::min(keep, bins); ++k) {
    for (std::size_t m : histogram[order[k]]) kept[m] = true;
  }
  std::vector<Match> out;
  for (std::size_t m = 0; m < matches.size(); ++m) {
    if (kept[m]) out.push_back(matches[m]);
  }
  return out;
}

KeypointGrid::KeypointGrid(const std::vector<Eigen::Vector2d>& points, const std::vector<int>& levels, cv::Size image,
                           int cell_size)
    : points_(points),
      levels_(levels),
      cell_size_(cell_size),
      columns_((image.width + cell_size - 1) / cell_size),
      rows_((image.height + cell_size - 1) / cell_size),
      cells_(static_cast<std::size_t>(columns_ * rows_)) {
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const int cx = static_cast<int>(std::floor(points_[i].x() / cell_size_));
    const int cy = static_cast<int>(std::floor(points_[i].y() / cell_size_));
    if (cx < 0 || cy < 0 || cx >= columns_ || cy >= rows_) continue;  // undistorted outside the image
    cells_[static_cast<std::size_t>(cy * columns_ + cx)].push_back(static_cast<int>(i));
  }
}

std::vector<int> KeypointGrid::within(const Eigen::Vector2d& centre, double radius, int min_level,
                                      int max_level) const {
  std::vector<int> out;
  const int x0 = std::max(0, static_cast<int>(std::floor((centre.x() - radius) / cell_size_)));
  const int x1 = std::min(columns_ - 1, static_cast<int>(std::floor((centre.x() + radius) / cell_size_)));
  const int y0 = std::max(0, static_cast<int>(std::floor((centre.y() - radius) / cell_size_)));
  const int y1 = std::min(rows_ - 1, static_cast<int>(std::floor((centre.y() + radius) / cell_size_)));
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      for (int index : cells_[static_cast<std::size_t>(cy * columns_ + cx)]) {
        const int level = levels_[static_cast<std::size_t>(index)];
        if (level < min_level || level > max_level) continue;
        if ((points_[static_cast<std::size_t>(index)] - centre).squaredNorm() <= radius * radius) out.push_back(index);
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<Match> search_by_projection(const std::vector<ProjectedPoint>& points, const FeatureSet& frame,
                                        const KeypointGrid& grid, const std::vector<double>& scales,
                                        const ProjectionSearchOptions& options) {
  std::vector<Match> found;
  const int top = static_cast<int>(scales.size()) - 1;
  for (std::size_t p = 0; p < points.size(); ++p) {
    const ProjectedPoint& point = points[p];
    const int level = std::clamp(point.predicted_level, 0, top);
    const double radius = options.radius * scales[static_cast<std::size_t>(level)];
    int best = std::numeric_limits<int>::max(), second = best, best_index = -1, best_level = -1, second_level = -1;
    for (int index : grid.within(point.pixel, radius, level - 1, level)) {
      const int d = descriptor_distance(point.descriptor, frame.descriptors.ptr(index));
      const int octave = frame.keypoints[static_cast<std::size_t>(index)].octave;
      if (d < best) {
        second = best;
        second_level = best_level;
        best = d;
        best_index = index;
        best_level = octave;
      } else if (d < second) {
        second = d;
        second_level = octave;
      }
    }
    if (best_index < 0 || best > options.max_distance) continue;
    if (best_level == second_level && best >= options.ratio * second) continue;  // ambiguous
    found.push_back({static_cast<int>(p), best_index, best});
  }
  return unique_train(std::move(found));
}

int predict_level(double distance, double reference_distance, int reference_level, double scale_factor, int levels) {
  // Seen from reference_distance at reference_level; closer means a coarser level.
  const double ratio = reference_distance * std::pow(scale_factor, reference_level) / distance;
  const int level = static_cast<int>(std::ceil(std::log(ratio) / std::log(scale_factor) - 1e-9));
  return std::clamp(level, 0, levels - 1);
}

double scale_step(const std::vector<double>& scales) { return scales.size() > 1 ? scales[1] : 1.0; }

KeypointGrid keypoint_grid(const FeatureSet& features, cv::Size image) {
  std::vector<int> levels;
  levels.reserve(features.keypoints.size());
  for (const cv::KeyPoint& k : features.keypoints) levels.push_back(k.octave);
  return KeypointGrid(features.undistorted, levels, image);
}

cv::Mat descriptor_rows(const cv::Mat& descriptors, const std::vector<int>& rows) {
  cv::Mat out(static_cast<int>(rows.size()), descriptors.cols, descriptors.type());
  for (std::size_t r = 0; r < rows.size(); ++r) descriptors.row(rows[r]).copyTo(out.row(static_cast<int>(r)));
  return out;
}

}  // namespace sp
