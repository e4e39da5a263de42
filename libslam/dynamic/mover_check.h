#pragma once
// Unlabelled movers (dynamic.motion_check: full): things no masker labels -- a pushed box, a
// carried bag -- found by their depth, so their features stay out of tracking and the map.
//
// Moved in: after tracking a frame, each pixel of its depth image (at 1/scale) is moved into an
// earlier frame with the two tracked poses and compared with that frame's depth there. A still
// surface is where the earlier frame saw it, or hidden there behind something nearer (occlusion
// and parallax only ever hide); a surface the earlier frame saw *through* -- its depth there was
// farther than the surface, everywhere within neighbourhood_px -- was not there then: it moved
// in. That one-sided test is why occlusion boundaries, the usual failure of depth warping, give
// no false movers: the nearest depth of the neighbourhood is taken, so a pose error of a few
// pixels at an edge still meets the nearer side. Two baselines (baseline_frames and
// long_baseline_frames back) catch fast movers at once and slow ones within a second; a surface
// moving within its own plane (a box's face sliding sideways) shows only at its leading edge on
// the short baseline and whole on the long one. The moved pixels are cleaned (an opening), kept in
// groups of min_region_px, and grown over the surface they are on -- neighbours of continuous
// depth within grow_depth_m of the group's median depth, at most grow_px beyond it -- so the mask
// covers the object's face and not the wall behind it (the floor it stands on joins only within
// grow_depth_m of its depth).
//
// Poses not good enough to judge: with a pose a degree off (a blurred frame in fast rotation),
// every slanted surface seems to have moved in. A baseline whose moved share (of the cells seen
// in both frames, known movers such as masked people left out) exceeds max_moved_share gives no
// evidence.
//
// Seen through: a map point in view whose measured depth is farther than the point (everywhere
// within the neighbourhood) is free space now: the thing it was on has gone. After
// see_through_frames such frames in a row the point leaves the map. That is how points made on an
// object while it stood still leave once it moves (its new features are masked by the test
// above; its old points would otherwise stay as ghosts where it was), and it removes badly
// triangulated points floating in front of walls too.
//
// Depth images: RGB-D depth, or for stereo the rectified pair's block-matching depth
// (FramePreparation computes both at 1/scale). Distortion: rays come from the camera model, so
// registered RGB-D depth of a distorted camera is handled.
#include <deque>
#include <optional>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/pinhole.h"
#include "core/se3.h"
#include "dynamic/dynamic_options.h"

namespace sp {

struct MoverMask {
  cv::Mat mask;                     // CV_8UC1 at image resolution, 255 = on a mover; empty when nothing moved
  std::size_t moved_px = 0;         // pixels (at image resolution) that moved in, before cleaning and growing
  std::size_t regions = 0;          // groups kept
  std::size_t masked_px = 0;        // pixels of the final mask
  std::vector<double> moved_share;  // per baseline compared: the share of cells that moved in
  double milliseconds = 0.0;
};

// A map point in view, for the see-through test: its id and its position in the current camera.
struct PointInView {
  long long id = -1;
  Eigen::Vector3d X_c = Eigen::Vector3d::Zero();
};

class MoverCheck {
 public:
  // camera: the image the depth belongs to (RGB-D: the colour camera it is registered to; stereo:
  // the rectified left camera). stereo_noise_per_m2: for depth from stereo matching, its error's
  // growth with z^2 (disparity error / bf), added to the tolerance's; 0 for RGB-D.
  MoverCheck(const MoverCheckOptions& options, const PinholeCamera& camera, double stereo_noise_per_m2 = 0.0);

  // After tracking frame `frame` at T_cw; depth: metres at 1/scale (CV_32F, 0 = none); exclusion:
  // the frame's exclusion mask (image pixels, non-zero = a known mover such as a person; may be
  // empty). The frame is remembered for later frames' baselines.
  MoverMask detect(std::size_t frame, const SE3& T_cw, const cv::Mat& depth, const cv::Mat& exclusion = {});
  // Of `points` (in the camera of the frame detect() was last called with), those seen through in
  // see_through_frames consecutive calls; a point not seen through in a call restarts its count.
  std::vector<long long> seen_through(const std::vector<PointInView>& points);
  // Tracking lost or a new map: earlier frames are no baseline (their poses are in another map).
  void reset();

  // The depth image at 1/scale the test works on: a raw 16-bit RGB-D image (metres = raw /
  // factor) sampled at each cell's centre pixel; out-of-range depths become 0.
  static cv::Mat scaled_depth(const cv::Mat& raw, double factor, int scale, double near, double far);

 private:
  struct Past {
    std::size_t frame = 0;
    SE3 T_cw;
    cv::Mat nearest;  // the depth's minimum over the neighbourhood (CV_32F; kFar where none)
  };
  const Past* reference(std::size_t frame, int frames_back) const;
  cv::Mat nearest_depth(const cv::Mat& depth) const;
  double vote(const Past& past, const SE3& T_cw, const cv::Mat& depth, const cv::Mat& masked, cv::Mat& moved) const;
  cv::Mat regions(const cv::Mat& moved, const cv::Mat& depth, MoverMask& out) const;
  cv::Mat grow(const cv::Mat& own, const cv::Mat& depth) const;
  double tolerance(double z) const { return options_.tolerance_m + per_m2_ * z * z; }

  MoverCheckOptions options_;
  PinholeCamera camera_;
  double per_m2_;  // the tolerance's growth with z^2
  cv::Mat rays_;   // CV_32FC3 at 1/scale: the camera-frame point at depth 1 of each cell's centre pixel
  std::deque<Past> history_;
  std::unordered_map<long long, int> see_through_streak_;
};

}  // namespace sp
