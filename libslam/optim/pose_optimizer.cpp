#include "optim/pose_optimizer.h"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>

#include "core/error.h"

namespace sp {

namespace {

double squared_error(const ProjectionModel& model, const PoseObservation& observation, const double* pose) {
  const double* parameters[1] = {pose};
  const Measurement& m = observation.measurement;
  if (m.stereo()) return squared_residual(StereoPoseResidual(model, m, observation.point_w), parameters);
  return squared_residual(MonoPoseResidual(model, m, observation.point_w), parameters);
}

}  // namespace

PoseResult optimize_pose(const SE3& initial_T_cw, const std::vector<PoseObservation>& observations,
                         const ProjectionModel& model, const PoseOptimizerOptions& options) {
  if (observations.empty()) throw Error("pose optimisation needs at least one observation");
  PoseBlock pose = pose_to_block(initial_T_cw);
  std::vector<bool> inlier(observations.size(), true);
  for (int round = 0; round < options.rounds; ++round) {
    const bool robust = round + 1 < options.rounds || options.robust_last_round;
    ceres::Problem::Options problem_options;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    Se3Manifold manifold;
    problem.AddParameterBlock(pose.data(), kPoseAmbient, &manifold);
    int used = 0;
    for (std::size_t i = 0; i < observations.size(); ++i) {
      if (!inlier[i]) continue;
      const Measurement& m = observations[i].measurement;
      const double threshold = m.stereo() ? options.chi2_stereo : options.chi2_mono;
      ceres::LossFunction* loss = robust ? new ceres::HuberLoss(std::sqrt(threshold)) : nullptr;
      ceres::CostFunction* cost =
          m.stereo() ? static_cast<ceres::CostFunction*>(new StereoPoseResidual(model, m, observations[i].point_w))
                     : new MonoPoseResidual(model, m, observations[i].point_w);
      problem.AddResidualBlock(cost, loss, pose.data());
      ++used;
    }
    if (used == 0) break;
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = options.iterations_per_round;
    solver.num_threads = 1;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const double threshold = observations[i].measurement.stereo() ? options.chi2_stereo : options.chi2_mono;
      inlier[i] = squared_error(model, observations[i], pose.data()) <= threshold;
    }
  }
  PoseResult result;
  result.T_cw = block_to_pose(pose.data());
  result.inlier = inlier;
  for (bool in : inlier) result.inliers += in ? 1 : 0;
  return result;
}

}  // namespace sp
