#pragma once
// ORB features spread over the whole image at every pyramid level.
//
// Per level: FAST corners at orb.ini_fast (non-maximum suppressed) over the whole level. Corners
// on excluded pixels (ExclusionMask, checked at the level-0 pixel of the corner's final position)
// are dropped at once. A quadtree splits the level until it has as many leaves as the level's
// quota and keeps the strongest corner of each leaf, so features spread over the image. When the
// strong corners cannot fill the quota, the level is divided into cells of about kCellSize
// pixels and each cell without a strong corner gets a second FAST pass at orb.min_fast
// (ORB-SLAM's fallback for weakly textured regions); those weak corners are distributed the same
// way over the slots left. Measured on a TUM frame (docs/BENCHMARKS.md): letting weak corners
// compete with strong ones for slots, as a per-cell two-threshold pass does, lowered
// repeatability under a rotation+zoom from 0.81 to 0.72, so weak corners only fill what strong
// ones leave. One whole-level pass replaces ORB-SLAM's FAST call per cell. Quotas follow the level areas
// (a geometric series in 1/scale_factor^2); a level that falls short hands its deficit to the
// next. Orientation is the intensity centroid over a disc of radius 15; descriptors are 256-bit
// steered BRIEF on the level blurred with a 7x7 Gaussian (sigma 2), the pattern pre-rotated to
// whole degrees.
//
// The BRIEF test pattern is Stillpoint's own: 256 point pairs drawn once from an isotropic
// Gaussian (sigma = patch/5, the BRIEF paper's G II) with a fixed seed, kept inside the radius-15
// disc so that any rotation stays in the patch. (ORB's learned pattern is not copied.)
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "camera/pinhole.h"
#include "feature/exclusion_mask.h"
#include "feature/orb_options.h"

namespace sp {

struct FeatureSet {
  std::vector<cv::KeyPoint> keypoints;       // level-0 raw pixel coordinates; octave = level
  std::vector<Eigen::Vector2d> undistorted;  // the same keypoints in the undistorted image
  cv::Mat descriptors;                       // one row of 32 bytes (256 bits) per keypoint, CV_8UC1
  std::size_t masked_out = 0;                // FAST corners dropped because they were excluded
  std::vector<cv::Mat> pyramid;              // the level images (level 0 = the input), for stereo refinement
  std::size_t size() const { return keypoints.size(); }
};

class OrbExtractor {
 public:
  static constexpr int kPatchSize = 31;
  static constexpr int kHalfPatch = 15;
  static constexpr int kDescriptorBytes = 32;
  static constexpr int kCellSize = 32;

  // camera: undistorts keypoint coordinates (pass a camera without distortion for rectified images).
  OrbExtractor(const OrbOptions& options, const PinholeCamera& camera);

  // grey: CV_8UC1 of the camera's size. mask: empty, or the image's size. quota_share: the share
  // of orb.n_features to keep (every level's quota scaled), e.g. for a region of the image.
  FeatureSet extract(const cv::Mat& grey, const ExclusionMask& mask = {}, double quota_share = 1.0) const;
  // Both sides of a mask in one pass (one pyramid, one FAST pass per level): first exactly what
  // extract(grey, mask) gives, second the features on the excluded pixels with `inside_share` of
  // the quota, from strong corners only (no weak pass inside the mask); its masked_out counts the
  // corners outside. An empty mask gives an empty second set.
  std::pair<FeatureSet, FeatureSet> extract_both(const cv::Mat& grey, const ExclusionMask& mask,
                                                 double inside_share) const;

  // The orientation [deg] the extractor gives a keypoint at `centre` of a level image.
  float orientation(const cv::Mat& grey, cv::Point centre) const;

  const std::vector<double>& scales() const { return scales_; }  // scale_factor^level
  const std::vector<int>& quotas() const { return quotas_; }
  const OrbOptions& options() const { return options_; }

 private:
  struct SideWork;   // one side of the mask at one level
  struct LevelWork;  // one pyramid level while it is processed
  std::pair<FeatureSet, FeatureSet> extract_sides(const cv::Mat& grey, const ExclusionMask& mask, double quota_share,
                                                  std::optional<double> inside_share) const;
  void describe(const cv::Mat& padded, const cv::Mat& blurred, int level, SideWork& side) const;
  FeatureSet assemble(std::vector<LevelWork>& work, bool inside) const;
  // excluded: when given, receives the corners on excluded pixels.
  void detect_strong(const cv::Mat& padded, int level, const cv::Mat& mask, std::vector<cv::KeyPoint>& out,
                     std::size_t& masked_out, std::vector<cv::KeyPoint>* excluded = nullptr) const;
  void detect_weak(const cv::Mat& padded, int level, const cv::Mat& mask, const std::vector<cv::KeyPoint>& strong,
                   std::vector<cv::KeyPoint>& out, std::size_t& masked_out) const;

  OrbOptions options_;
  PinholeCamera camera_;
  std::vector<double> scales_;
  std::vector<int> quotas_;
  std::vector<int> disc_extent_;  // half-width of the radius-15 disc at each row offset
  static constexpr int kAngleSteps = 360;
  std::vector<cv::Point> pattern_;                        // 512 points: pairs (2i, 2i+1)
  std::vector<std::vector<cv::Point>> rotated_patterns_;  // the pattern rotated by 0..359 degrees
};

// Hamming distance between two 32-byte descriptors.
int descriptor_distance(const unsigned char* a, const unsigned char* b);

}  // namespace sp
