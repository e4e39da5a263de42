#pragma once
// Similarity transforms between two keyframes' 3D points, and their robust estimation (loop and
// merge verification, loop/loop_detector.h).
//
// S_ab maps coordinates in frame b to frame a: x_a = s R x_b + t. RGB-D and stereo measure metric
// depth, so loop closing estimates S with the scale fixed to 1 (a rigid transform); the estimator
// is written for Sim(3) (fix_scale = false) so monocular maps can use it later.
//
// estimate_similarity(): RANSAC over 3D-3D correspondences. Each hypothesis is the closed-form
// least-squares alignment (Umeyama 1991, Eigen::umeyama) of three random correspondences; a
// correspondence is an inlier when the point of each side, carried into the other camera, projects
// within the chi-square 95 % bound (2 dof) of the keypoint observed there, scaled by that
// keypoint's level sigma; both directions must agree (ORB-SLAM's test). The best hypothesis is
// re-estimated from all its inliers and the inliers re-counted. The random draws come from a
// seeded generator, so a sequential run repeats exactly.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "core/se3.h"
#include "optim/pose_optimizer.h"
#include "optim/reprojection.h"

namespace sp {

struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return scale * (R * x) + t; }
  Similarity operator*(const Similarity& other) const;
  Similarity inverse() const;
  SE3 rigid() const;  // the rotation and translation (the scale is dropped)
  static Similarity from(const SE3& T);
};

// One point seen in two keyframes a and b: its coordinates in each camera frame and the undistorted
// keypoint that observed it there, with that keypoint's level scale [px].
struct PointPair {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  Eigen::Vector2d uv_a = Eigen::Vector2d::Zero();
  Eigen::Vector2d uv_b = Eigen::Vector2d::Zero();
  double sigma_a = 1.0;
  double sigma_b = 1.0;
};

struct SimilarityRansacOptions {
  int iterations = 300;          // hypotheses drawn at most
  std::size_t min_inliers = 20;  // correspondences a hypothesis needs to be accepted
  bool fix_scale = true;         // RGB-D/stereo: scale 1
  double chi2 = kChi2Mono95;     // per side, on the squared reprojection error / sigma^2
  unsigned seed = 1;             // of the hypothesis draws (deterministic)
};

struct SimilarityEstimate {
  bool found = false;
  Similarity S_ab;
  std::vector<bool> inlier;  // per correspondence
  std::size_t inliers = 0;
};

// The least-squares similarity a = S b over every pair (at least 3, not collinear); fix_scale: s = 1.
Similarity align(const std::vector<PointPair>& pairs, bool fix_scale);

// Whether pair `p` agrees with S_ab under the camera `model` (both reprojections within chi2).
bool agrees(const PointPair& p, const Similarity& S_ab, const Similarity& S_ba, const ProjectionModel& model,
            double chi2);

SimilarityEstimate estimate_similarity(const std::vector<PointPair>& pairs, const ProjectionModel& model,
                                       const SimilarityRansacOptions& options = {});

}  // namespace sp
