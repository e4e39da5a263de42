#include "optim/bundle_adjustment.h"

#include <ceres/ceres.h>

#include <cmath>

#include "optim/schur_ba.h"

namespace sp {

namespace {

double squared(const ProjectionModel& model, const BaObservation& o, const double* pose, const double* point) {
  const double* parameters[2] = {pose, point};
  if (o.measurement.stereo()) return squared_residual(StereoResidual(model, o.measurement), parameters);
  return squared_residual(MonoResidual(model, o.measurement), parameters);
}

// Ends the solve early when the stop flag is raised.
class StopCallback final : public ceres::IterationCallback {
 public:
  explicit StopCallback(const std::atomic<bool>* stop) : stop_(stop) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return stop_ && stop_->load() ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* stop_;
};

// One pass; returns Ceres' summary.
ceres::Solver::Summary solve(std::vector<PoseBlock>& poses, std::vector<Eigen::Vector3d>& points,
                             const std::vector<BaPose>& input, const std::vector<BaObservation>& observations,
                             const std::vector<bool>& outlier, const ProjectionModel& model, int iterations,
                             bool robust, const BaOptions& options, const std::atomic<bool>* stop) {
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  Se3Manifold manifold;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    if (outlier[i]) continue;
    const BaObservation& o = observations[i];
    const double threshold = o.measurement.stereo() ? options.chi2_stereo : options.chi2_mono;
    ceres::LossFunction* loss = robust ? new ceres::HuberLoss(std::sqrt(threshold)) : nullptr;
    ceres::CostFunction* cost = o.measurement.stereo()
                                    ? static_cast<ceres::CostFunction*>(new StereoResidual(model, o.measurement))
                                    : new MonoResidual(model, o.measurement);
    problem.AddResidualBlock(cost, loss, poses[o.pose].data(), points[o.point].data());
  }
  for (std::size_t p = 0; p < poses.size(); ++p) {
    if (!problem.HasParameterBlock(poses[p].data())) continue;
    problem.SetManifold(poses[p].data(), &manifold);
    if (input[p].fixed) problem.SetParameterBlockConstant(poses[p].data());
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::SPARSE_SCHUR;
  solver.max_num_iterations = iterations;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  StopCallback callback(stop);
  solver.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  return summary;
}

BaPassStats pass_stats(const ceres::Solver::Summary& summary) {
  return {static_cast<int>(summary.iterations.size()) - 1,  // the first entry is the start
          summary.termination_type == ceres::CONVERGENCE, summary.initial_cost, summary.final_cost};
}

void add_pass(const BaPassStats& pass, bool first, BaSolveStats& stats) {
  stats.iterations += pass.iterations;
  stats.converged = first ? pass.converged : stats.converged && pass.converged;
  if (first) stats.initial_cost = pass.initial_cost;
  stats.final_cost = pass.final_cost;
}

// One pass by the solver the problem's size calls for (bundle_adjustment.h).
BaPassStats run_pass(std::vector<PoseBlock>& poses, std::vector<Eigen::Vector3d>& points,
                     const std::vector<BaPose>& input, const std::vector<BaObservation>& observations,
                     const std::vector<bool>& outlier, const ProjectionModel& model, int iterations, bool robust,
                     const BaOptions& options, const std::atomic<bool>* stop) {
  int optimised = 0;
  for (const BaPose& p : input) optimised += p.fixed ? 0 : 1;
  if (optimised > options.dense_max_poses) {
    return pass_stats(solve(poses, points, input, observations, outlier, model, iterations, robust, options, stop));
  }
  std::vector<SE3> window;
  std::vector<bool> fixed;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    window.push_back(block_to_pose(poses[i].data()));
    fixed.push_back(input[i].fixed);
  }
  BaPassSettings settings;
  settings.max_iterations = iterations;
  settings.huber_mono = robust ? options.chi2_mono : 0.0;
  settings.huber_stereo = robust ? options.chi2_stereo : 0.0;
  const BaPassStats stats = schur_ba_pass(window, fixed, points, observations, outlier, model, settings, stop);
  for (std::size_t i = 0; i < poses.size(); ++i) poses[i] = pose_to_block(window[i]);
  return stats;
}

}  // namespace

BaResult bundle_adjust(const std::vector<BaPose>& input, const std::vector<Eigen::Vector3d>& input_points,
                       const std::vector<BaObservation>& observations, const ProjectionModel& model,
                       const BaOptions& options, const std::atomic<bool>* stop) {
  std::vector<PoseBlock> poses;
  poses.reserve(input.size());
  for (const BaPose& p : input) poses.push_back(pose_to_block(p.T_cw));
  std::vector<Eigen::Vector3d> points = input_points;
  std::vector<bool> outlier(observations.size(), false);
  BaSolveStats stats;
  if (!observations.empty()) {
    add_pass(
        run_pass(poses, points, input, observations, outlier, model, options.first_iterations, true, options, stop),
        true, stats);
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const BaObservation& o = observations[i];
      const double threshold = o.measurement.stereo() ? options.chi2_stereo : options.chi2_mono;
      outlier[i] = squared(model, o, poses[o.pose].data(), points[o.point].data()) > threshold;
    }
    if (!(stop && stop->load())) {
      add_pass(
          run_pass(poses, points, input, observations, outlier, model, options.second_iterations, false, options, stop),
          false, stats);
    } else {
      stats.converged = false;
    }
    for (std::size_t i = 0; i < observations.size(); ++i) {
      const BaObservation& o = observations[i];
      const double threshold = o.measurement.stereo() ? options.chi2_stereo : options.chi2_mono;
      outlier[i] = outlier[i] || squared(model, o, poses[o.pose].data(), points[o.point].data()) > threshold;
    }
  }
  BaResult result;
  for (const PoseBlock& p : poses) result.poses.push_back(block_to_pose(p.data()));
  result.points = std::move(points);
  result.outlier = std::move(outlier);
  result.stats = stats;
  return result;
}

}  // namespace sp
