#include "loop/pose_graph.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Geometry>

#include "core/error.h"

namespace sp {

namespace {

class RelativePoseResidual {
 public:
  RelativePoseResidual(const SE3& T_ij, double weight)
      : t_ij_(T_ij.translation()), q_ij_inverse_(Eigen::Quaterniond(T_ij.rotation()).conjugate()), weight_(weight) {}

  template <typename T>
  bool operator()(const T* t_i, const T* q_i, const T* t_j, const T* q_j, T* residual) const {
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    using Quaternion = Eigen::Quaternion<T>;
    const Eigen::Map<const Vector3> ti(t_i), tj(t_j);
    const Eigen::Map<const Quaternion> qi(q_i), qj(q_j);
    const Quaternion q_ij = qi * qj.conjugate();  // R_iw R_jw^T
    const Vector3 t_ij = ti - q_ij * tj;
    const Quaternion error = q_ij_inverse_.cast<T>() * q_ij;
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r.template head<3>() = T(weight_) * (t_ij - t_ij_.cast<T>());
    r.template tail<3>() = T(2.0 * weight_) * error.vec();
    return true;
  }

 private:
  Eigen::Vector3d t_ij_;
  Eigen::Quaterniond q_ij_inverse_;
  double weight_;
};

struct PoseBlocks {
  std::vector<Eigen::Vector3d> translations;
  std::vector<Eigen::Quaterniond> rotations;
};

double total_cost(ceres::Problem& problem) {
  double cost = 0.0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  return cost;
}

}  // namespace

PoseGraphResult optimise_pose_graph(const std::vector<SE3>& poses, const std::vector<bool>& fixed,
                                    const std::vector<PoseGraphEdge>& edges, const PoseGraphOptions& options) {
  if (fixed.size() != poses.size()) throw Error("pose graph: one fixed flag per pose needed");
  PoseBlocks blocks;
  for (const SE3& T : poses) {
    blocks.translations.push_back(T.translation());
    blocks.rotations.emplace_back(T.rotation());
  }
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion;
  for (const PoseGraphEdge& e : edges) {
    if (e.i >= poses.size() || e.j >= poses.size() || e.i == e.j)
      throw Error("pose graph: edge (" + std::to_string(e.i) + ", " + std::to_string(e.j) + ") between unknown nodes");
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseResidual, 6, 3, 4, 3, 4>(
        new RelativePoseResidual(e.T_ij, e.weight));
    problem.AddResidualBlock(cost, nullptr, blocks.translations[e.i].data(), blocks.rotations[e.i].coeffs().data(),
                             blocks.translations[e.j].data(), blocks.rotations[e.j].coeffs().data());
  }
  for (std::size_t n = 0; n < poses.size(); ++n) {
    double* t = blocks.translations[n].data();
    double* q = blocks.rotations[n].coeffs().data();
    if (!problem.HasParameterBlock(t)) continue;  // a node without edges stays where it is
    problem.SetManifold(q, &quaternion);
    if (fixed[n]) {
      problem.SetParameterBlockConstant(t);
      problem.SetParameterBlockConstant(q);
    }
  }
  PoseGraphResult result;
  result.initial_cost = edges.empty() ? 0.0 : total_cost(problem);
  if (!edges.empty()) {
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver.max_num_iterations = options.iterations;
    solver.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    result.final_cost = summary.final_cost;
    result.iterations = static_cast<int>(summary.iterations.size());
  }
  for (std::size_t n = 0; n < poses.size(); ++n) {
    SE3 T = SE3::Identity();
    T.linear() = blocks.rotations[n].normalized().toRotationMatrix();
    T.translation() = blocks.translations[n];
    result.poses.push_back(T);
  }
  return result;
}

}  // namespace sp
