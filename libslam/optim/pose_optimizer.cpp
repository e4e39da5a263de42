#include "optim/pose_optimizer.h"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>

#include "core/error.h"

namespace sp {

namespace {

std::unique_ptr<ceres::CostFunction> pose_residual(const ProjectionModel& model, const PoseObservation& observation) {
  const Measurement& m = observation.measurement;
  if (m.stereo()) return std::make_unique<StereoPoseResidual>(model, m, observation.point_w);
  return std::make_unique<MonoPoseResidual>(model, m, observation.point_w);
}

}  // namespace

// The residuals and the two robust losses are made once and lent to each round's problem
// (DO_NOT_TAKE_OWNERSHIP): a round allocates only Ceres's own blocks, not two objects per
// observation. Tracking solves this 2-3 times per frame with ~500 observations.
PoseResult optimize_pose(const SE3& initial_T_cw, const std::vector<PoseObservation>& observations,
                         const ProjectionModel& model, const PoseOptimizerOptions& options, const PosePrior* prior) {
  if (observations.empty()) throw Error("pose optimisation needs at least one observation");
  const std::unique_ptr<PosePriorResidual> prior_residual =
      prior ? std::make_unique<PosePriorResidual>(*prior) : nullptr;
  PoseBlock pose = pose_to_block(initial_T_cw);
  std::vector<std::unique_ptr<ceres::CostFunction>> residuals;
  residuals.reserve(observations.size());
  for (const PoseObservation& observation : observations) residuals.push_back(pose_residual(model, observation));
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
      const bool stereo = observations[i].measurement.stereo();
      ceres::LossFunction* loss =
          robust ? (stereo ? static_cast<ceres::LossFunction*>(&stereo_loss) : &mono_loss) : nullptr;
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

}  // namespace sp
