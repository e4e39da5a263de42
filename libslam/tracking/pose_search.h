#pragma once
// The two steps every pose estimate in tracking is made of (frame tracking and relocalisation):
// match map points to a frame's keypoints by projecting them with a pose guess, and optimise the
// pose from the matches (pose-only, robust; outliers are dropped from the matches).
#include <vector>

#include "camera/pinhole.h"
#include "map/map.h"
#include "optim/pose_prior.h"
#include "optim/reprojection.h"
#include "tracking/tracking_frame.h"

namespace sp {

class PoseSearch {
 public:
  PoseSearch(const ProjectionModel& model, const PinholeCamera& camera, std::vector<double> scales);

  // Projects the candidate points (skipping those already in `matched`) with T_cw and matches
  // each to the best unmatched keypoint within radius x level scale; returns how many were added.
  // candidate_angles (optional, one per candidate): the keypoint orientation [deg] each candidate
  // had in the frame it comes from; the matches are then kept only when their orientation change
  // agrees with most others' (a rigid view change turns every keypoint alike: ORB-SLAM's check in
  // frame-to-frame tracking), which drops matches to look-alike texture a wrong guess lands on.
  std::size_t match_by_projection(const TrackingFrame& frame, const std::vector<Id>& candidates, const Map& map,
                                  const SE3& T_cw, double radius, std::vector<Id>& matched,
                                  const std::vector<float>* candidate_angles = nullptr) const;
  // Optimises T_cw from the matches (and the prior, when given); outliers (and matches to points
  // no longer in the map) are cleared. Returns the inliers (0, with every match cleared, when
  // fewer than 3 matches).
  std::size_t optimize(const TrackingFrame& frame, const Map& map, SE3& T_cw, std::vector<Id>& matched,
                       const PosePrior* prior = nullptr) const;

  // Whether keypoint i of the frame, seen at T_cw, agrees with the point at X_w: its squared
  // reprojection error within the chi-square 95 % gate optimisation uses (3 dof with depth).
  bool agrees(const TrackingFrame& frame, std::size_t i, const Eigen::Vector3d& X_w, const SE3& T_cw) const;

  const std::vector<double>& scales() const { return scales_; }
  const PinholeCamera& camera() const { return camera_; }

 private:
  ProjectionModel model_;
  PinholeCamera camera_;
  std::vector<double> scales_;
};

}  // namespace sp
