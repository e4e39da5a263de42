#include "optim/pose_optimizer.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/error.h"
#include "optim/trust_region.h"

namespace sp {

namespace {

using Vector6 = Eigen::Matrix<double, kPoseTangent, 1>;
using Matrix6 = Eigen::Matrix<double, kPoseTangent, kPoseTangent>;

// The residual of one observation at a pose (reprojection.h).
template <int kRows>
bool residual_at(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const PoseObservation& observation,
                 const ProjectionModel& model, Eigen::Matrix<double, kRows, 1>& r,
                 Eigen::Matrix<double, kRows, kPoseTangent>* J) {
  return tangent_residual<kRows>(R, t, observation.point_w, observation.measurement, model, r, J);
}

// The squared residual of an observation; infinity behind the camera.
double squared_error(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const PoseObservation& observation,
                     const ProjectionModel& model) {
  if (observation.measurement.stereo()) {
    Eigen::Vector3d r;
    return residual_at<3>(R, t, observation, model, r, nullptr) ? r.squaredNorm()
                                                                : std::numeric_limits<double>::infinity();
  }
  Eigen::Vector2d r;
  return residual_at<2>(R, t, observation, model, r, nullptr) ? r.squaredNorm()
                                                              : std::numeric_limits<double>::infinity();
}

// One round's problem: the observations in it, their robust thresholds (0 = none) and the prior.
class RoundProblem {
 public:
  RoundProblem(const std::vector<PoseObservation>& observations, const std::vector<bool>& used,
               const ProjectionModel& model, const PoseOptimizerOptions& options, bool robust,
               const PosePriorResidual* prior)
      : observations_(observations), used_(used), model_(model), prior_(prior) {
    mono_threshold_ = robust ? options.chi2_mono : 0.0;
    stereo_threshold_ = robust ? options.chi2_stereo : 0.0;
  }

  // Half the robust cost at T (Ceres's convention); with normal equations when H and g are given.
  // Nullopt when some point of the round is behind the camera there.
  std::optional<double> evaluate(const SE3& T, Matrix6* H, Vector6* g) const {
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    double cost = 0.0;
    if (H) H->setZero();
    if (g) g->setZero();
    for (std::size_t i = 0; i < observations_.size(); ++i) {
      if (!used_[i]) continue;
      const bool ok = observations_[i].measurement.stereo()
                          ? add<3>(R, t, observations_[i], stereo_threshold_, cost, H, g)
                          : add<2>(R, t, observations_[i], mono_threshold_, cost, H, g);
      if (!ok) return std::nullopt;
    }
    if (prior_) add_prior(T, cost, H, g);
    return 0.5 * cost;
  }

 private:
  template <int kRows>
  bool add(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const PoseObservation& observation, double threshold,
           double& cost, Matrix6* H, Vector6* g) const {
    Eigen::Matrix<double, kRows, 1> r;
    Eigen::Matrix<double, kRows, kPoseTangent> J;
    if (!residual_at<kRows>(R, t, observation, model_, r, H ? &J : nullptr)) return false;
    const Robust robust = huber(r.squaredNorm(), threshold);
    cost += robust.rho;
    if (H) {
      H->noalias() += robust.weight * J.transpose() * J;
      g->noalias() += robust.weight * J.transpose() * r;
    }
    return true;
  }

  void add_prior(const SE3& T, double& cost, Matrix6* H, Vector6* g) const {
    const PoseBlock block = pose_to_block(T);
    const double* parameters[1] = {block.data()};
    Vector6 r;
    Eigen::Matrix<double, kPoseTangent, kPoseAmbient, Eigen::RowMajor> J_ambient;
    double* jacobians[1] = {J_ambient.data()};
    prior_->Evaluate(parameters, r.data(), H ? jacobians : nullptr);
    cost += r.squaredNorm();
    if (H) {
      const Matrix6 J = J_ambient.leftCols<kPoseTangent>();
      H->noalias() += J.transpose() * J;
      g->noalias() += J.transpose() * r;
    }
  }

  const std::vector<PoseObservation>& observations_;
  const std::vector<bool>& used_;
  const ProjectionModel& model_;
  const PosePriorResidual* prior_;
  double mono_threshold_ = 0.0, stereo_threshold_ = 0.0;
};

// The pose with its rotation made orthonormal again (through the unit quaternion, as the pose
// blocks of the other optimisers): the product of many updates, and a caller's extrapolated pose,
// drift from a rotation.
SE3 orthonormal(const SE3& T) { return block_to_pose(pose_to_block(T).data()); }

void solve_round(const RoundProblem& problem, SE3& T, int max_iterations) {
  Matrix6 H;
  Vector6 g;
  std::optional<double> cost = problem.evaluate(T, &H, &g);
  if (!cost) return;  // cannot happen: the round leaves out points behind the camera
  TrustRegionRadius region;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    if (g.lpNorm<Eigen::Infinity>() <= TrustRegion::kGradientTolerance) return;
    const Vector6 diagonal = H.diagonal().cwiseMax(TrustRegion::kMinDiagonal).cwiseMin(TrustRegion::kMaxDiagonal);
    Matrix6 damped = H;
    damped.diagonal() += diagonal / region.radius();
    const Vector6 step = -damped.ldlt().solve(g);
    const double predicted = -(g.dot(step) + 0.5 * step.dot(H * step));
    const SE3 candidate = orthonormal(se3_exp(step) * T);
    const std::optional<double> candidate_cost =
        step.allFinite() ? problem.evaluate(candidate, nullptr, nullptr) : std::nullopt;
    const double relative = candidate_cost && predicted > 0.0 ? (*cost - *candidate_cost) / predicted : -1.0;
    if (relative < TrustRegion::kMinRelativeDecrease) {
      region.reject();
      continue;
    }
    const double pose_size = pose_to_block(T).norm();
    const double decrease = *cost - *candidate_cost;
    T = candidate;
    region.accept(relative);
    if (step.norm() <= TrustRegion::kParameterTolerance * (pose_size + TrustRegion::kParameterTolerance)) return;
    if (decrease <= TrustRegion::kFunctionTolerance * *cost) return;
    cost = problem.evaluate(T, &H, &g);
  }
}

}  // namespace

// A dense 6x6 solver: one pass over the observations builds the normal equations; nothing is
// allocated per observation or per round. It replaces Ceres here (the same residuals, losses,
// schedule and tolerances: tests/cpp/optim compares the two), because Ceres's per-problem set-up
// was most of the time of tracking's 2-3 pose optimisations per frame and grew with the heap's
// age over a long run (docs/BENCHMARKS.md, "Live speed").
PoseResult optimize_pose(const SE3& initial_T_cw, const std::vector<PoseObservation>& observations,
                         const ProjectionModel& model, const PoseOptimizerOptions& options, const PosePrior* prior) {
  if (observations.empty()) throw Error("pose optimisation needs at least one observation");
  const std::optional<PosePriorResidual> prior_residual =
      prior ? std::optional<PosePriorResidual>(std::in_place, *prior) : std::nullopt;
  SE3 T = orthonormal(initial_T_cw);
  std::vector<bool> inlier(observations.size(), true);
  std::vector<bool> used(observations.size(), false);
  for (int round = 0; round < options.rounds; ++round) {
    const bool robust = round + 1 < options.rounds || options.robust_last_round;
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    std::size_t count = 0;
    for (std::size_t i = 0; i < observations.size(); ++i) {
      // a point behind the camera at the round's start stays out of the round (an outlier)
      used[i] = inlier[i] && (R * observations[i].point_w + t).z() >= kMinResidualDepth;
      count += used[i] ? 1 : 0;
    }
    if (count == 0) break;
    const RoundProblem problem(observations, used, model, options, robust, prior_residual ? &*prior_residual : nullptr);
    solve_round(problem, T, options.iterations_per_round);
    const Eigen::Matrix3d R_after = T.linear();
    const Eigen::Vector3d t_after = T.translation();
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const double threshold = observations[i].measurement.stereo() ? options.chi2_stereo : options.chi2_mono;
      inlier[i] = squared_error(R_after, t_after, observations[i], model) <= threshold;
    }
  }
  PoseResult result;
  result.T_cw = T;
  result.inlier = inlier;
  for (bool in : inlier) result.inliers += in ? 1 : 0;
  return result;
}

}  // namespace sp
