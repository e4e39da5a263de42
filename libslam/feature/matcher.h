#pragma once
// Descriptor matching: brute force with cross-check (tests, initialisation), the ratio test, the
// rotation-consistency histogram, a grid index over keypoints for radius search, and search by
// projection (map points projected into a frame with a predicted pyramid level).
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "feature/orb_extractor.h"

namespace sp {

struct Match {
  int query = -1;    // index in the first set (or the projected point)
  int train = -1;    // index in the second set (the frame's keypoint)
  int distance = 0;  // Hamming distance
};

// Descriptor distance thresholds (bits of 256). ORB descriptors of the same point typically differ
// by < 50 bits; unrelated ones by ~128.
inline constexpr int kStrictDistance = 50;
inline constexpr int kLooseDistance = 100;

// Mutual nearest neighbours with distance <= max_distance.
std::vector<Match> match_cross_check(const cv::Mat& query, const cv::Mat& train, int max_distance = kLooseDistance);

// Nearest neighbour accepted when best < ratio * second best and best <= max_distance; each train
// descriptor is used at most once (the closer query wins).
std::vector<Match> match_ratio(const cv::Mat& query, const cv::Mat& train, double ratio,
                               int max_distance = kLooseDistance);

// Keeps matches whose keypoint rotation (train angle - query angle) falls in the `keep` most
// populated of `bins` histogram bins: a rigid view change rotates all features alike.
std::vector<Match> filter_by_rotation(const std::vector<Match>& matches, const std::vector<cv::KeyPoint>& query,
                                      const std::vector<cv::KeyPoint>& train, int bins = 30, int keep = 3);
// The same with each match's rotation [deg] given (rotations[m] for matches[m]).
std::vector<Match> filter_by_rotation(const std::vector<Match>& matches, const std::vector<float>& rotations,
                                      int bins = 30, int keep = 3);

// Buckets keypoint positions into square cells for radius queries.
class KeypointGrid {
 public:
  KeypointGrid(const std::vector<Eigen::Vector2d>& points, const std::vector<int>& levels, cv::Size image,
               int cell_size = 16);
  // Indices of points within `radius` of `centre` whose level lies in [min_level, max_level].
  std::vector<int> within(const Eigen::Vector2d& centre, double radius, int min_level, int max_level) const;

 private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<int> levels_;
  int cell_size_, columns_, rows_;
  std::vector<std::vector<int>> cells_;
};

// A map point as seen from a frame: where it projects (undistorted pixels), at which pyramid
// level it should appear, and its representative descriptor.
struct ProjectedPoint {
  Eigen::Vector2d pixel;
  int predicted_level = 0;
  const unsigned char* descriptor = nullptr;  // 32 bytes, owned by the caller
};

struct ProjectionSearchOptions {
  double radius = 3.0;  // [px] search radius at level 0; grows with the predicted level's scale
  int max_distance = kLooseDistance;
  double ratio = 0.8;  // best < ratio * second best (when both are on the same level)
};

// For each projected point, the best keypoint of the frame near its projection at levels
// predicted_level - 1 .. predicted_level; a keypoint is given to at most one point (the closest).
std::vector<Match> search_by_projection(const std::vector<ProjectedPoint>& points, const FeatureSet& frame,
                                        const KeypointGrid& grid, const std::vector<double>& scales,
                                        const ProjectionSearchOptions& options);

// The pyramid level at which a point seen from `distance` should be detected, given the distance
// at which it was seen at level `reference_level` (scale invariance: one level per scale factor).
int predict_level(double distance, double reference_distance, int reference_level, double scale_factor, int levels);

// The pyramid's scale step (scales[1] / scales[0]) from the per-level scales; 1 for one level.
double scale_step(const std::vector<double>& scales);

// The grid of a feature set's undistorted keypoints (with their levels), for projection searches.
KeypointGrid keypoint_grid(const FeatureSet& features, cv::Size image);

// The descriptor rows `rows` of `descriptors`, in that order, as one matrix.
cv::Mat descriptor_rows(const cv::Mat& descriptors, const std::vector<int>& rows);

}  // namespace sp
