#pragma once
// The pose optimisation as Ceres solves it: the solver optim/pose_optimizer.cpp replaced, kept
// for the tests and the benchmark that compare the two (same residuals, losses and schedule; the
// rounds and the inlier classification of pose_optimizer.h). Ceres's Levenberg-Marquardt with its
// default trust region, DENSE_QR, one thread. One difference by design: a point behind the camera
// at a round's start makes Ceres's round fail (the pose stays), while ours leaves the point out.
#include <ceres/ceres.h>

#include <memory>
#include <vector>

#include "optim/pose_optimizer.h"
#include "optim/pose_prior.h"
#include "optim/reprojection.h"
#include "optim/se3_manifold.h"

namespace sp::reference {

inline PoseResult optimize_pose_with_ceres(const SE3& initial_T_cw, const std::vector<PoseObservation>& observations,
                                           const ProjectionModel& model, const PoseOptimizerOptions& options = {},
                                           const PosePrior* prior = nullptr) {
  std::unique_ptr<PosePriorResidual> prior_residual = prior ? std::make_unique<PosePriorResidual>(*prior) : nullptr;
  PoseBlock pose = pose_to_block(initial_T_cw);
  std::vector<std::unique_ptr<ceres::CostFunction>> residuals;
  for (const PoseObservation& o : observations) {
    if (o.measurement.stereo()) {
      residuals.push_back(std::make_unique<StereoPoseResidual>(model, o.measurement, o.point_w));
    } else {
      residuals.push_back(std::make_unique<MonoPoseResidual>(model, o.measurement, o.point_w));
    }
  }
  ceres::HuberLoss mono_loss(std::sqrt(options.chi2_mono)), stereo_loss(std::sqrt(options.chi2_stereo));
  std::vector<bool> inlier(observations.size(), true);
  for (int round = 0; round < options.rounds; ++round) {
    const bool robust = round + 1 < options.rounds || options.robust_last_round;
    ceres::Problem::Options problem_options;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    Se3Manifold manifold;
    problem.AddParameterBlock(pose.data(), kPoseAmbient, &manifold);
    int used = 0;
    for (std::size_t i = 0; i < observations.size(); ++i) {
      if (!inlier[i]) continue;
      ceres::LossFunction* loss = nullptr;
      if (robust) loss = observations[i].measurement.stereo() ? &stereo_loss : &mono_loss;
      problem.AddResidualBlock(residuals[i].get(), loss, pose.data());
      ++used;
    }
    if (used == 0) break;
    if (prior_residual) problem.AddResidualBlock(prior_residual.get(), nullptr, pose.data());
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = options.iterations_per_round;
    solver.num_threads = 1;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    const double* parameters[1] = {pose.data()};
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const double threshold = observations[i].measurement.stereo() ? options.chi2_stereo : options.chi2_mono;
      inlier[i] = squared_residual(*residuals[i], parameters) <= threshold;
    }
  }
  PoseResult result;
  result.T_cw = block_to_pose(pose.data());
  result.inlier = inlier;
  for (bool in : inlier) result.inliers += in ? 1 : 0;
  return result;
}

}  // namespace sp::reference
