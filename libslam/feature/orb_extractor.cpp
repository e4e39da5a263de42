#include "feature/orb_extractor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <queue>
#include <random>

#include "core/error.h"
#include "core/popcount.h"

namespace sp {

namespace {

constexpr int kPad = OrbExtractor::kHalfPatch + 1;  // reflection padding around each level
constexpr int kFastBorder = 3;                      // FAST needs 3 pixels around its centre
constexpr unsigned kPatternSeed = 0x5eed0b1e;
constexpr double kPatternSigma = OrbExtractor::kPatchSize / 5.0;
constexpr int kPatternPairs = 256;
constexpr double kBlurSigma = 2.0;
constexpr int kBlurSize = 7;

std::vector<cv::Point> make_pattern() {
  std::mt19937 rng(kPatternSeed);
  std::normal_distribution<double> normal(0.0, kPatternSigma);
  const int limit = OrbExtractor::kHalfPatch;
  auto draw = [&]() {
    for (;;) {
      const cv::Point p(static_cast<int>(std::lround(normal(rng))), static_cast<int>(std::lround(normal(rng))));
      if (p.x * p.x + p.y * p.y <= limit * limit) return p;
    }
  };
  std::vector<cv::Point> pattern;
  pattern.reserve(2 * kPatternPairs);
  while (pattern.size() < 2 * kPatternPairs) {
    const cv::Point a = draw(), b = draw();
    if (a == b) continue;
    pattern.push_back(a);
    pattern.push_back(b);
  }
  return pattern;
}

// Leaves of the quadtree over one level's corners.
struct Node {
  cv::Point2f lo, hi;
  std::vector<int> members;  // indices into the level's corners
};

// The strongest corner of a node (ties: the lower index, for repeatable output).
int strongest(const Node& node, const std::vector<cv::KeyPoint>& corners) {
  return *std::max_element(node.members.begin(), node.members.end(), [&](int a, int b) {
    return corners[a].response < corners[b].response || (corners[a].response == corners[b].response && a > b);
  });
}

std::vector<int> distribute(const std::vector<cv::KeyPoint>& corners, cv::Size size, int quota) {
  if (quota <= 0 || corners.empty()) return {};
  if (static_cast<int>(corners.size()) <= quota) {
    std::vector<int> all(corners.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    return all;
  }
  // Roughly square root nodes; then the most crowded leaf is split into four until there are as
  // many leaves as the quota (or every leaf holds one corner).
  const int roots = std::max(1, static_cast<int>(std::lround(static_cast<double>(size.width) / size.height)));
  const float root_width = static_cast<float>(size.width) / roots;
  std::vector<Node> nodes(static_cast<std::size_t>(roots));
  for (int r = 0; r < roots; ++r) {
    nodes[r].lo = {r * root_width, 0.0f};
    nodes[r].hi = {(r + 1) * root_width, static_cast<float>(size.height)};
  }
  for (std::size_t i = 0; i < corners.size(); ++i) {
    nodes[std::min(roots - 1, static_cast<int>(corners[i].pt.x / root_width))].members.push_back(static_cast<int>(i));
  }
  using Entry = std::pair<std::size_t, std::size_t>;  // (members, node index): most crowded first
  std::priority_queue<Entry> splittable;
  std::size_t leaves = 0;
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    if (nodes[n].members.empty()) continue;
    ++leaves;
    if (nodes[n].members.size() > 1) splittable.push({nodes[n].members.size(), n});
  }
  constexpr float kMinSide = 1.0f;  // [px] a node this small is not split further
  while (!splittable.empty() && static_cast<int>(leaves) < quota) {
    const std::size_t index = splittable.top().second;
    splittable.pop();
    Node node = std::move(nodes[index]);
    nodes[index].members.clear();
    if (node.hi.x - node.lo.x < kMinSide || node.hi.y - node.lo.y < kMinSide) {
      nodes[index] = std::move(node);
      continue;
    }
    const cv::Point2f mid = (node.lo + node.hi) * 0.5f;
    Node child[4] = {{node.lo, mid, {}},
                     {{mid.x, node.lo.y}, {node.hi.x, mid.y}, {}},
                     {{node.lo.x, mid.y}, {mid.x, node.hi.y}, {}},
                     {mid, node.hi, {}}};
    for (int member : node.members) {
      const cv::Point2f& p = corners[member].pt;
      child[(p.x >= mid.x ? 1 : 0) + (p.y >= mid.y ? 2 : 0)].members.push_back(member);
    }
    --leaves;
    for (Node& c : child) {
      if (c.members.empty()) continue;
      ++leaves;
      nodes.push_back(std::move(c));
      if (nodes.back().members.size() > 1) splittable.push({nodes.back().members.size(), nodes.size() - 1});
    }
  }
  std::vector<int> best;
  best.reserve(leaves);
  for (const Node& node : nodes) {
    if (!node.members.empty()) best.push_back(strongest(node, corners));
  }
  if (static_cast<int>(best.size()) > quota) {
    std::nth_element(best.begin(), best.begin() + quota, best.end(), [&](int a, int b) {
      return corners[a].response > corners[b].response || (corners[a].response == corners[b].response && a < b);
    });
    best.resize(static_cast<std::size_t>(quota));
  }
  std::sort(best.begin(), best.end());
  return best;
}

float intensity_centroid_angle(const cv::Mat& image, cv::Point centre, const std::vector<int>& extent) {
  // Angle of the vector from the centre to the intensity centroid of the disc (Rosin's measure).
  int m01 = 0, m10 = 0;
  const int half = OrbExtractor::kHalfPatch;
  for (int dy = -half; dy <= half; ++dy) {
    const unsigned char* row = image.ptr<unsigned char>(centre.y + dy) + centre.x;
    const int reach = extent[static_cast<std::size_t>(std::abs(dy))];
    int row_sum = 0;
    for (int dx = -reach; dx <= reach; ++dx) {
      row_sum += row[dx];
      m10 += dx * row[dx];
    }
    m01 += dy * row_sum;
  }
  return cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
}

// Steered BRIEF with the pattern pre-rotated to whole degrees (steering error <= 0.5 deg).
void steered_brief(const cv::Mat& blurred, cv::Point centre, const std::vector<cv::Point>& rotated,
                   unsigned char* out) {
  const unsigned char* origin = blurred.ptr<unsigned char>(centre.y) + centre.x;
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(blurred.step[0]);
  auto value = [&](const cv::Point& p) { return origin[p.y * step + p.x]; };
  for (int byte = 0; byte < OrbExtractor::kDescriptorBytes; ++byte) {
    unsigned char bits = 0;
    for (int bit = 0; bit < 8; ++bit) {
      const std::size_t pair = static_cast<std::size_t>(byte * 8 + bit);
      bits |= static_cast<unsigned char>((value(rotated[2 * pair]) < value(rotated[2 * pair + 1]) ? 1 : 0) << bit);
    }
    out[byte] = bits;
  }
}

}  // namespace

float OrbExtractor::orientation(const cv::Mat& grey, cv::Point centre) const {
  if (centre.x < kHalfPatch || centre.y < kHalfPatch || centre.x >= grey.cols - kHalfPatch ||
      centre.y >= grey.rows - kHalfPatch) {
    throw Error("orientation needs the whole radius-15 disc inside the image");
  }
  return intensity_centroid_angle(grey, centre, disc_extent_);
}

SP_POPCOUNT_CLONES int descriptor_distance(const unsigned char* a, const unsigned char* b) {
  int distance = 0;
  for (int i = 0; i < OrbExtractor::kDescriptorBytes; i += 8) {
    std::uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    distance += __builtin_popcountll(x ^ y);
  }
  return distance;
}

OrbExtractor::OrbExtractor(const OrbOptions& options, const PinholeCamera& camera)
    : options_(options), camera_(camera), pattern_(make_pattern()) {
  Issues issues;
  validate(options, issues, "orb");
  issues.throw_if_any("ORB options");
  scales_.resize(static_cast<std::size_t>(options.levels));
  for (int level = 0; level < options.levels; ++level) scales_[level] = std::pow(options.scale_factor, level);
  // Quotas proportional to level area: a geometric series with ratio 1/scale_factor^2.
  const double ratio = 1.0 / (options.scale_factor * options.scale_factor);
  const double first = options.n_features * (1.0 - ratio) / (1.0 - std::pow(ratio, options.levels));
  int assigned = 0;
  quotas_.resize(scales_.size());
  for (int level = 0; level + 1 < options.levels; ++level) {
    quotas_[level] = static_cast<int>(std::lround(first * std::pow(ratio, level)));
    assigned += quotas_[level];
  }
  quotas_.back() = std::max(0, options.n_features - assigned);
  rotated_patterns_.resize(kAngleSteps);
  for (int degrees = 0; degrees < kAngleSteps; ++degrees) {
    const double angle = degrees * CV_PI / 180.0, c = std::cos(angle), s = std::sin(angle);
    for (const cv::Point& p : pattern_) {
      rotated_patterns_[degrees].emplace_back(cvRound(c * p.x - s * p.y), cvRound(s * p.x + c * p.y));
    }
  }
  disc_extent_.resize(kHalfPatch + 1);
  for (int dy = 0; dy <= kHalfPatch; ++dy) {
    disc_extent_[dy] = static_cast<int>(std::floor(std::sqrt(kHalfPatch * kHalfPatch - dy * dy + 0.5)));
  }
}

namespace {

// Whether a level corner's final (level-0) position falls on an excluded pixel.
bool excluded_at_level0(const cv::Mat& mask, const cv::KeyPoint& corner, float scale) {
  if (mask.empty()) return false;
  const cv::Point2f at_level0 = corner.pt * scale;  // exactly the keypoint's final position
  const int x0 = std::min(mask.cols - 1, cvRound(at_level0.x));
  const int y0 = std::min(mask.rows - 1, cvRound(at_level0.y));
  return mask.at<unsigned char>(y0, x0) == ExclusionMask::kExcluded;
}

struct CellGrid {
  int columns, rows;
  float width, height;  // [px] of one cell
  CellGrid(cv::Size level, int cell_size)
      : columns(std::max(1, level.width / cell_size)),
        rows(std::max(1, level.height / cell_size)),
        width(static_cast<float>(level.width) / columns),
        height(static_cast<float>(level.height) / rows) {}
  std::size_t of(const cv::Point2f& p) const {
    const int cx = std::min(columns - 1, static_cast<int>(p.x / width));
    const int cy = std::min(rows - 1, static_cast<int>(p.y / height));
    return static_cast<std::size_t>(cy * columns + cx);
  }
};

}  // namespace

void OrbExtractor::detect_strong(const cv::Mat& padded, int level, const cv::Mat& mask, std::vector<cv::KeyPoint>& out,
                                 std::size_t& masked_out, std::vector<cv::KeyPoint>* excluded) const {
  const cv::Size size(padded.cols - 2 * kPad, padded.rows - 2 * kPad);
  const float scale = static_cast<float>(scales_[static_cast<std::size_t>(level)]);
  // FAST leaves out the 3-pixel border it needs itself, so no corner comes from the padding.
  std::vector<cv::KeyPoint> corners;
  cv::FAST(padded(cv::Rect(kPad, kPad, size.width, size.height)), corners, options_.ini_fast, true);
  for (const cv::KeyPoint& corner : corners) {
    if (!excluded_at_level0(mask, corner, scale)) {
      out.push_back(corner);
      continue;
    }
    ++masked_out;
    if (excluded) excluded->push_back(corner);
  }
}

void OrbExtractor::detect_weak(const cv::Mat& padded, int level, const cv::Mat& mask,
                               const std::vector<cv::KeyPoint>& strong, std::vector<cv::KeyPoint>& out,
                               std::size_t& masked_out) const {
  const cv::Size size(padded.cols - 2 * kPad, padded.rows - 2 * kPad);
  const float scale = static_cast<float>(scales_[static_cast<std::size_t>(level)]);
  const CellGrid grid(size, kCellSize);
  std::vector<bool> has_strong(static_cast<std::size_t>(grid.columns * grid.rows), false);
  for (const cv::KeyPoint& corner : strong) has_strong[grid.of(corner.pt)] = true;
  // Neighbouring empty cells of one row share a FAST call (each call has a fixed cost).
  for (int cy = 0; cy < grid.rows; ++cy) {
    for (int cx = 0; cx < grid.columns;) {
      if (has_strong[static_cast<std::size_t>(cy * grid.columns + cx)]) {
        ++cx;
        continue;
      }
      int end = cx;
      while (end < grid.columns && !has_strong[static_cast<std::size_t>(cy * grid.columns + end)]) ++end;
      const int x0 = static_cast<int>(std::lround(cx * grid.width)),
                x1 = static_cast<int>(std::lround(end * grid.width));
      const int y0 = static_cast<int>(std::lround(cy * grid.height));
      const int y1 = static_cast<int>(std::lround((cy + 1) * grid.height));
      cx = end;
      // FAST's own 3-pixel border is taken from the neighbouring cells, except at the level's edge.
      const int left = std::max(x0 - kFastBorder, 0), top = std::max(y0 - kFastBorder, 0);
      const int right = std::min(x1 + kFastBorder, size.width), bottom = std::min(y1 + kFastBorder, size.height);
      std::vector<cv::KeyPoint> weak;
      cv::FAST(padded(cv::Rect(kPad + left, kPad + top, right - left, bottom - top)), weak, options_.min_fast, true);
      for (cv::KeyPoint& corner : weak) {
        corner.pt += cv::Point2f(static_cast<float>(left), static_cast<float>(top));
        if (corner.pt.x < x0 || corner.pt.x >= x1 || corner.pt.y < y0 || corner.pt.y >= y1) continue;
        if (excluded_at_level0(mask, corner, scale)) {
          ++masked_out;
          continue;
        }
        out.push_back(corner);
      }
    }
  }
}

// The corners of one side of the mask at one level (outside: the features; inside: the features on
// excluded pixels, when asked for).
struct OrbExtractor::SideWork {
  std::vector<cv::KeyPoint> corners;  // strong corners, then (when needed) weak ones
  std::size_t strong_count = 0;
  std::size_t masked_out = 0;
  std::vector<int> kept;
  std::vector<cv::KeyPoint> keypoints;  // final, level-0 coordinates
  cv::Mat descriptors;
};

// One pyramid level while it is being processed.
struct OrbExtractor::LevelWork {
  cv::Mat image;    // the level, unpadded
  cv::Mat padded;   // reflected by kPad on every side
  cv::Mat blurred;  // the padded level blurred for descriptors
  SideWork outside, inside;
};

namespace {

int scaled_quota(int quota, double share) { return static_cast<int>(std::lround(quota * std::min(share, 1.0))); }

}  // namespace

void OrbExtractor::describe(const cv::Mat& padded, const cv::Mat& blurred, int level, SideWork& side) const {
  const float scale = static_cast<float>(scales_[static_cast<std::size_t>(level)]);
  side.descriptors.create(static_cast<int>(side.kept.size()), kDescriptorBytes, CV_8UC1);
  for (int index : side.kept) {
    cv::KeyPoint keypoint = side.corners[static_cast<std::size_t>(index)];
    const cv::Point centre(cvRound(keypoint.pt.x) + kPad, cvRound(keypoint.pt.y) + kPad);
    keypoint.angle = intensity_centroid_angle(padded, centre, disc_extent_);
    const int degrees = cvRound(keypoint.angle) % kAngleSteps;
    steered_brief(blurred, centre, rotated_patterns_[static_cast<std::size_t>(degrees)],
                  side.descriptors.ptr(static_cast<int>(side.keypoints.size())));
    keypoint.octave = level;
    keypoint.size = kPatchSize * scale;
    keypoint.pt = keypoint.pt * scale;
    side.keypoints.push_back(keypoint);
  }
}

FeatureSet OrbExtractor::assemble(std::vector<LevelWork>& work, bool inside) const {
  FeatureSet features;
  std::vector<cv::Mat> descriptor_blocks;
  for (LevelWork& w : work) {
    SideWork& side = inside ? w.inside : w.outside;
    features.masked_out += side.masked_out;
    features.keypoints.insert(features.keypoints.end(), side.keypoints.begin(), side.keypoints.end());
    if (!side.descriptors.empty()) descriptor_blocks.push_back(side.descriptors);
    features.pyramid.push_back(w.image);
  }
  if (descriptor_blocks.empty()) {
    features.descriptors.create(0, kDescriptorBytes, CV_8UC1);
  } else {
    cv::vconcat(descriptor_blocks, features.descriptors);
  }
  features.undistorted.reserve(features.keypoints.size());
  for (const cv::KeyPoint& keypoint : features.keypoints) {
    features.undistorted.push_back(camera_.undistort_point({keypoint.pt.x, keypoint.pt.y}));
  }
  return features;
}

FeatureSet OrbExtractor::extract(const cv::Mat& grey, const ExclusionMask& mask, double quota_share) const {
  return extract_sides(grey, mask, quota_share, std::nullopt).first;
}

std::pair<FeatureSet, FeatureSet> OrbExtractor::extract_both(const cv::Mat& grey, const ExclusionMask& mask,
                                                             double inside_share) const {
  return extract_sides(grey, mask, 1.0, inside_share);
}

std::pair<FeatureSet, FeatureSet> OrbExtractor::extract_sides(const cv::Mat& grey, const ExclusionMask& mask,
                                                              double quota_share,
                                                              std::optional<double> inside_share) const {
  if (grey.type() != CV_8UC1) throw Error("ORB extraction needs an 8-bit single-channel image");
  if (!mask.empty() && mask.size() != grey.size()) throw Error("the exclusion mask must have the image's size");
  const bool inside = inside_share.has_value() && !mask.empty();
  int levels = 0;
  while (levels < options_.levels &&
         std::min(grey.cols, grey.rows) / scales_[static_cast<std::size_t>(levels)] >= kPatchSize) {
    ++levels;
  }
  std::vector<LevelWork> work(static_cast<std::size_t>(levels));
  // Levels are independent until their quotas are settled, and again afterwards: both stages run
  // level-parallel (cv::parallel_for_, so cv::setNumThreads governs it). The output does not
  // depend on the thread count.
  cv::parallel_for_(cv::Range(0, levels), [&](const cv::Range& range) {
    for (int level = range.start; level < range.end; ++level) {
      LevelWork& w = work[static_cast<std::size_t>(level)];
      const double scale = scales_[static_cast<std::size_t>(level)];
      w.image = grey;
      if (level > 0) {
        cv::resize(grey, w.image, cv::Size(cvRound(grey.cols / scale), cvRound(grey.rows / scale)), 0, 0,
                   cv::INTER_LINEAR);
      }
      cv::copyMakeBorder(w.image, w.padded, kPad, kPad, kPad, kPad, cv::BORDER_REFLECT_101);
      detect_strong(w.padded, level, mask.pixels(), w.outside.corners, w.outside.masked_out,
                    inside ? &w.inside.corners : nullptr);
      w.outside.strong_count = w.outside.corners.size();
      w.inside.strong_count = w.inside.corners.size();
    }
  });
  int carried = 0, carried_inside = 0;  // quota a previous level could not fill
  for (int level = 0; level < levels; ++level) {
    LevelWork& w = work[static_cast<std::size_t>(level)];
    SideWork& out = w.outside;
    const int quota = scaled_quota(quotas_[static_cast<std::size_t>(level)], quota_share) + carried;
    out.kept = distribute(out.corners, w.image.size(), quota);
    if (static_cast<int>(out.kept.size()) < quota) {
      // Too few strong corners: the weak pass fills empty cells, and its corners fill what is left.
      std::vector<cv::KeyPoint> weak;
      detect_weak(w.padded, level, mask.pixels(), out.corners, weak, out.masked_out);
      const std::vector<int> extra = distribute(weak, w.image.size(), quota - static_cast<int>(out.kept.size()));
      for (int index : extra) out.kept.push_back(static_cast<int>(out.strong_count) + index);
      out.corners.insert(out.corners.end(), weak.begin(), weak.end());
    }
    carried = quota - static_cast<int>(out.kept.size());
    if (!inside) continue;
    // Inside the mask: strong corners only (a weak pass there would search every cell outside it).
    const int inside_quota = scaled_quota(quotas_[static_cast<std::size_t>(level)], *inside_share) + carried_inside;
    w.inside.kept = distribute(w.inside.corners, w.image.size(), inside_quota);
    carried_inside = inside_quota - static_cast<int>(w.inside.kept.size());
  }
  cv::parallel_for_(cv::Range(0, levels), [&](const cv::Range& range) {
    for (int level = range.start; level < range.end; ++level) {
      LevelWork& w = work[static_cast<std::size_t>(level)];
      if (w.outside.kept.empty() && w.inside.kept.empty()) continue;
      // Blurring the level and then padding it by reflection equals blurring the padded level
      // (the kernel is symmetric), on fewer pixels.
      cv::Mat blurred_level;
      cv::GaussianBlur(w.image, blurred_level, cv::Size(kBlurSize, kBlurSize), kBlurSigma, kBlurSigma,
                       cv::BORDER_REFLECT_101);
      cv::copyMakeBorder(blurred_level, w.blurred, kPad, kPad, kPad, kPad, cv::BORDER_REFLECT_101);
      describe(w.padded, w.blurred, level, w.outside);
      describe(w.padded, w.blurred, level, w.inside);
    }
  });
  FeatureSet outside_features = assemble(work, false);
  FeatureSet inside_features = inside ? assemble(work, true) : FeatureSet{};
  return {std::move(outside_features), std::move(inside_features)};
}

}  // namespace sp
