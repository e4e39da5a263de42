#include "dynamic/mover_check.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/stopwatch.h"

namespace sp {

namespace {

constexpr float kNoDepth = 1e9F;  // a cell of a nearest-depth image with no depth around it

int radius_cells(int pixels, int scale) { return (pixels + scale - 1) / scale; }

cv::Mat disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

}  // namespace

MoverCheck::MoverCheck(const MoverCheckOptions& options, const PinholeCamera& camera, double stereo_noise_per_m2)
    : options_(options), camera_(camera), per_m2_(options.tolerance_per_m2 + stereo_noise_per_m2) {
  const int s = options_.scale;
  rays_.create(camera.height() / s, camera.width() / s, CV_32FC3);
  for (int v = 0; v < rays_.rows; ++v) {
    for (int u = 0; u < rays_.cols; ++u) {
      const Eigen::Vector2d pixel(u * s + s / 2, v * s + s / 2);
      const Eigen::Vector3d X = camera.unproject(pixel, 1.0);
      rays_.at<cv::Vec3f>(v, u) = cv::Vec3f(static_cast<float>(X.x()), static_cast<float>(X.y()), 1.0F);
    }
  }
}

cv::Mat MoverCheck::scaled_depth(const cv::Mat& raw, double factor, int scale, double near, double far) {
  cv::Mat out(raw.rows / scale, raw.cols / scale, CV_32F, cv::Scalar(0));
  for (int v = 0; v < out.rows; ++v) {
    for (int u = 0; u < out.cols; ++u) {
      const double z = raw.at<std::uint16_t>(v * scale + scale / 2, u * scale + scale / 2) / factor;
      if (z >= near && z <= far) out.at<float>(v, u) = static_cast<float>(z);
    }
  }
  return out;
}

void MoverCheck::reset() {
  history_.clear();
  see_through_streak_.clear();
}

const MoverCheck::Past* MoverCheck::reference(std::size_t frame, int frames_back) const {
  for (auto it = history_.rbegin(); it != history_.rend(); ++it) {
    if (it->frame + static_cast<std::size_t>(frames_back) <= frame) return &*it;
  }
  return nullptr;
}

cv::Mat MoverCheck::nearest_depth(const cv::Mat& depth) const {
  cv::Mat filled = depth.clone();
  filled.setTo(kNoDepth, depth <= 0.0F);
  cv::Mat nearest;
  cv::erode(filled, nearest, disc(radius_cells(options_.neighbourhood_px, options_.scale)));
  return nearest;
}

// Cells of `depth` whose surface the earlier frame saw through (its nearest depth there is
// farther). Returns the share of the cells seen in both frames that did: with a good pose only
// the movers do; a pose a degree off makes every slanted surface seem to.
double MoverCheck::vote(const Past& past, const SE3& T_cw, const cv::Mat& depth, const cv::Mat& masked,
                        cv::Mat& moved) const {
  const Eigen::Isometry3f T_pc = (past.T_cw * T_cw.inverse()).cast<float>();
  const int s = options_.scale;
  std::size_t compared = 0, through = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (z <= 0.0F || z > options_.max_depth_m) continue;
      if (!masked.empty() && masked.at<unsigned char>(v, u)) continue;
      const cv::Vec3f& ray = rays_.at<cv::Vec3f>(v, u);
      const Eigen::Vector3f X_p = T_pc * Eigen::Vector3f(ray[0] * z, ray[1] * z, z);
      if (X_p.z() <= 0.0F) continue;
      const Eigen::Vector2d pixel = camera_.project(X_p.cast<double>());
      const int pu = static_cast<int>(std::floor(pixel.x() / s)), pv = static_cast<int>(std::floor(pixel.y() / s));
      if (pu < 0 || pv < 0 || pu >= past.nearest.cols || pv >= past.nearest.rows) continue;
      const float seen = past.nearest.at<float>(pv, pu);
      if (seen >= kNoDepth) continue;
      ++compared;
      if (seen <= X_p.z() + tolerance(X_p.z())) continue;
      moved.at<unsigned char>(v, u) = 255;
      ++through;
    }
  }
  const double overlap = static_cast<double>(compared) / static_cast<double>(depth.total());
  if (overlap < options_.min_overlap) return 1.0;  // too little seen by both to judge the poses
  return static_cast<double>(through) / static_cast<double>(compared);
}

// The cells joined to `own` (the region's moved cells) through neighbours of continuous depth
// within grow_depth_m of the region's median depth: the rest of the moving surface.
cv::Mat MoverCheck::grow(const cv::Mat& own, const cv::Mat& depth) const {
  std::vector<float> depths;
  std::vector<cv::Point> frontier;
  for (int v = 0; v < own.rows; ++v) {
    for (int u = 0; u < own.cols; ++u) {
      if (!own.at<unsigned char>(v, u)) continue;
      depths.push_back(depth.at<float>(v, u));
      frontier.emplace_back(u, v);
    }
  }
  std::nth_element(depths.begin(), depths.begin() + static_cast<long>(depths.size() / 2), depths.end());
  const float median = depths[depths.size() / 2];
  cv::Mat region = own.clone();
  const cv::Point steps[] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  while (!frontier.empty()) {
    const cv::Point cell = frontier.back();
    frontier.pop_back();
    const float z = depth.at<float>(cell);
    for (const cv::Point& step : steps) {
      const cv::Point next = cell + step;
      if (next.x < 0 || next.y < 0 || next.x >= own.cols || next.y >= own.rows) continue;
      if (region.at<unsigned char>(next)) continue;
      const float zn = depth.at<float>(next);
      if (zn <= 0.0F || std::abs(zn - median) > options_.grow_depth_m || std::abs(zn - z) > tolerance(z)) continue;
      region.at<unsigned char>(next) = 255;
      frontier.push_back(next);
    }
  }
  return region;
}

// The moved cells, cleaned, in groups of min_region_px, each grown over its surface (grow()) up
// to grow_px beyond its bounding box.
cv::Mat MoverCheck::regions(const cv::Mat& moved, const cv::Mat& depth, MoverMask& out) const {
  const int s = options_.scale;
  cv::Mat opened, labels, stats, centroids;
  cv::morphologyEx(moved, opened, cv::MORPH_OPEN, disc(1));
  const int count = cv::connectedComponentsWithStats(opened, labels, stats, centroids, 8, CV_32S);
  cv::Mat mask(moved.size(), CV_8UC1, cv::Scalar(0));
  const int reach = radius_cells(options_.grow_px, s);
  for (int label = 1; label < count; ++label) {
    if (stats.at<int>(label, cv::CC_STAT_AREA) * s * s < options_.min_region_px) continue;
    const cv::Rect box =
        cv::Rect(stats.at<int>(label, cv::CC_STAT_LEFT) - reach, stats.at<int>(label, cv::CC_STAT_TOP) - reach,
                 stats.at<int>(label, cv::CC_STAT_WIDTH) + 2 * reach,
                 stats.at<int>(label, cv::CC_STAT_HEIGHT) + 2 * reach) &
        cv::Rect(0, 0, moved.cols, moved.rows);
    ++out.regions;
    mask(box) |= grow(labels(box) == label, depth(box));
  }
  return mask;
}

MoverMask MoverCheck::detect(std::size_t frame, const SE3& T_cw, const cv::Mat& depth, const cv::Mat& exclusion) {
  const Stopwatch time;
  MoverMask out;
  if (depth.empty()) return out;
  cv::Mat moved(depth.size(), CV_8UC1, cv::Scalar(0));
  cv::Mat masked;  // the exclusion mask at 1/scale: known movers are neither evidence nor yardstick
  if (!exclusion.empty()) cv::resize(exclusion, masked, depth.size(), 0, 0, cv::INTER_NEAREST);
  std::vector<int> baselines{options_.baseline_frames};
  if (options_.long_baseline_frames > options_.baseline_frames) baselines.push_back(options_.long_baseline_frames);
  for (int frames_back : baselines) {
    const Past* past = reference(frame, frames_back);
    if (!past) continue;
    cv::Mat votes(depth.size(), CV_8UC1, cv::Scalar(0));
    const double share = vote(*past, T_cw, depth, masked, votes);
    out.moved_share.push_back(share);
    if (share <= options_.max_moved_share) moved |= votes;  // else the poses are not good enough to judge
  }
  const int s = options_.scale;
  out.moved_px = static_cast<std::size_t>(cv::countNonZero(moved)) * static_cast<std::size_t>(s * s);
  const cv::Mat cells = out.moved_px ? regions(moved, depth, out) : cv::Mat();
  if (out.regions > 0) {
    cv::resize(cells, out.mask, cv::Size(camera_.width(), camera_.height()), 0, 0, cv::INTER_NEAREST);
    out.masked_px = static_cast<std::size_t>(cv::countNonZero(out.mask));
  }
  history_.push_back({frame, T_cw, nearest_depth(depth)});
  const auto kept = static_cast<std::size_t>(std::max(options_.baseline_frames, options_.long_baseline_frames));
  while (history_.front().frame + kept < frame) history_.pop_front();
  out.milliseconds = time.milliseconds();
  return out;
}

std::vector<long long> MoverCheck::seen_through(const std::vector<PointInView>& points) {
  std::unordered_map<long long, int> streaks;
  std::vector<long long> through;
  if (history_.empty()) return through;
  const cv::Mat& nearest = history_.back().nearest;
  const int s = options_.scale;
  for (const PointInView& point : points) {
    const double z = point.X_c.z();
    if (z <= 0.0 || z > options_.max_depth_m) continue;
    const Eigen::Vector2d pixel = camera_.project(point.X_c);
    const int u = static_cast<int>(std::floor(pixel.x() / s)), v = static_cast<int>(std::floor(pixel.y() / s));
    if (u < 0 || v < 0 || u >= nearest.cols || v >= nearest.rows) continue;
    const float seen = nearest.at<float>(v, u);
    if (!(seen < kNoDepth && seen > z + tolerance(z))) continue;
    const auto it = see_through_streak_.find(point.id);
    const int streak = (it == see_through_streak_.end() ? 0 : it->second) + 1;
    if (streak >= options_.see_through_frames) through.push_back(point.id);
    streaks[point.id] = streak;
  }
  see_through_streak_ = std::move(streaks);
  return through;
}

}  // namespace sp
