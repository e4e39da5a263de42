#include "optim/schur_ba.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <optional>

#include "optim/bundle_adjustment.h"
#include "optim/trust_region.h"

namespace sp {

namespace {

using Vector6 = Eigen::Matrix<double, kPoseTangent, 1>;
using Matrix6 = Eigen::Matrix<double, kPoseTangent, kPoseTangent>;
using Matrix63 = Eigen::Matrix<double, kPoseTangent, 3>;
constexpr std::size_t kNotOptimised = static_cast<std::size_t>(-1);

// The normal equations J^T J delta = -J^T r in blocks: per optimised pose (U, its gradient), per
// point (V, its gradient) and per observation of an optimised pose the pose-point block W.
struct Normals {
  std::vector<Matrix6> U;
  std::vector<Vector6> g_pose;
  std::vector<Eigen::Matrix3d> V;
  std::vector<Eigen::Vector3d> g_point;
  std::vector<Matrix63> W;  // per observation (zero for a fixed pose or one left out)

  void reset(std::size_t poses, std::size_t points, std::size_t observations) {
    U.assign(poses, Matrix6::Zero());
    g_pose.assign(poses, Vector6::Zero());
    V.assign(points, Eigen::Matrix3d::Zero());
    g_point.assign(points, Eigen::Vector3d::Zero());
    W.assign(observations, Matrix63::Zero());
  }
};

struct Step {
  std::vector<Vector6> pose;  // per optimised pose
  std::vector<Eigen::Vector3d> point;
};

class WindowProblem {
 public:
  WindowProblem(const std::vector<bool>& fixed, std::size_t points, const std::vector<BaObservation>& observations,
                const std::vector<bool>& used, const ProjectionModel& model, const BaPassSettings& settings)
      : observations_(observations), used_(used), model_(model), settings_(settings) {
    variable_.assign(fixed.size(), kNotOptimised);
    for (std::size_t i = 0; i < fixed.size(); ++i) {
      if (!fixed[i]) variable_[i] = optimised_++;
    }
    // the observations of each point (compressed rows), for the elimination
    by_point_start_.assign(points + 1, 0);
    for (std::size_t o = 0; o < observations.size(); ++o) {
      if (used[o]) ++by_point_start_[observations[o].point + 1];
    }
    for (std::size_t j = 0; j < points; ++j) by_point_start_[j + 1] += by_point_start_[j];
    by_point_.resize(by_point_start_.back());
    std::vector<std::size_t> next(by_point_start_.begin(), by_point_start_.end() - 1);
    for (std::size_t o = 0; o < observations.size(); ++o) {
      if (used[o]) by_point_[next[observations[o].point]++] = o;
    }
  }

  std::size_t optimised() const { return optimised_; }

  // Half the robust cost; the normal equations too when `normals` is given. Nullopt when a point
  // of the pass is behind its camera.
  std::optional<double> evaluate(const std::vector<SE3>& poses, const std::vector<Eigen::Vector3d>& points,
                                 Normals* normals) const {
    if (normals) normals->reset(optimised_, points.size(), observations_.size());
    double cost = 0.0;
    for (std::size_t o = 0; o < observations_.size(); ++o) {
      if (!used_[o]) continue;
      const bool ok = observations_[o].measurement.stereo()
                          ? add<3>(o, poses, points, settings_.huber_stereo, cost, normals)
                          : add<2>(o, poses, points, settings_.huber_mono, cost, normals);
      if (!ok) return std::nullopt;
    }
    return 0.5 * cost;
  }

  // The step for damping 1 / radius (D = the clamped diagonal of J^T J), by the Schur complement.
  // False when the reduced system cannot be solved.
  bool solve(const Normals& n, double radius, Step& step) const {
    const auto damp = [radius](auto m) {
      m.diagonal() += m.diagonal().cwiseMax(TrustRegion::kMinDiagonal).cwiseMin(TrustRegion::kMaxDiagonal) / radius;
      return m;
    };
    const auto size = static_cast<Eigen::Index>(kPoseTangent * optimised_);
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(size, size);
    Eigen::VectorXd b(size);
    for (std::size_t a = 0; a < optimised_; ++a) {
      S.block<kPoseTangent, kPoseTangent>(block(a), block(a)) = damp(n.U[a]);
      b.segment<kPoseTangent>(block(a)) = -n.g_pose[a];
    }
    std::vector<Eigen::Matrix3d> V_inverse(n.V.size());
    for (std::size_t j = 0; j < n.V.size(); ++j) {
      V_inverse[j] = damp(n.V[j]).inverse();
      for (std::size_t x = by_point_start_[j]; x < by_point_start_[j + 1]; ++x) {
        const std::size_t o = by_point_[x];
        const std::size_t a = pose_of(o);
        if (a == kNotOptimised) continue;
        const Matrix63 Y = n.W[o] * V_inverse[j];
        b.segment<kPoseTangent>(block(a)).noalias() += Y * n.g_point[j];
        for (std::size_t y = x; y < by_point_start_[j + 1]; ++y) {
          const std::size_t other = by_point_[y];
          const std::size_t c = pose_of(other);
          if (c == kNotOptimised) continue;
          const Matrix6 product = Y * n.W[other].transpose();
          S.block<kPoseTangent, kPoseTangent>(block(a), block(c)).noalias() -= product;
          if (c != a) S.block<kPoseTangent, kPoseTangent>(block(c), block(a)).noalias() -= product.transpose();
        }
      }
    }
    step.pose.assign(optimised_, Vector6::Zero());
    if (size > 0) {
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
      if (ldlt.info() != Eigen::Success) return false;
      const Eigen::VectorXd solution = ldlt.solve(b);
      if (!solution.allFinite()) return false;
      for (std::size_t a = 0; a < optimised_; ++a) step.pose[a] = solution.segment<kPoseTangent>(block(a));
    }
    step.point.assign(n.V.size(), Eigen::Vector3d::Zero());
    for (std::size_t j = 0; j < n.V.size(); ++j) {
      Eigen::Vector3d rhs = -n.g_point[j];
      for (std::size_t x = by_point_start_[j]; x < by_point_start_[j + 1]; ++x) {
        const std::size_t o = by_point_[x];
        const std::size_t a = pose_of(o);
        if (a != kNotOptimised) rhs.noalias() -= n.W[o].transpose() * step.pose[a];
      }
      step.point[j] = V_inverse[j] * rhs;
      if (!step.point[j].allFinite()) return false;
    }
    return true;
  }

  // The decrease the quadratic model predicts for a step: -(g^T d + d^T (J^T J) d / 2).
  double predicted_decrease(const Normals& n, const Step& step) const {
    double linear = 0.0, quadratic = 0.0;
    for (std::size_t a = 0; a < optimised_; ++a) {
      linear += n.g_pose[a].dot(step.pose[a]);
      quadratic += step.pose[a].dot(n.U[a] * step.pose[a]);
    }
    for (std::size_t j = 0; j < n.V.size(); ++j) {
      linear += n.g_point[j].dot(step.point[j]);
      quadratic += step.point[j].dot(n.V[j] * step.point[j]);
    }
    for (std::size_t o = 0; o < observations_.size(); ++o) {
      const std::size_t a = pose_of(o);
      if (used_[o] && a != kNotOptimised) {
        quadratic += 2.0 * step.pose[a].dot(n.W[o] * step.point[observations_[o].point]);
      }
    }
    return -(linear + 0.5 * quadratic);
  }

  double gradient_max_norm(const Normals& n) const {
    double norm = 0.0;
    for (const Vector6& g : n.g_pose) norm = std::max(norm, g.lpNorm<Eigen::Infinity>());
    for (const Eigen::Vector3d& g : n.g_point) norm = std::max(norm, g.lpNorm<Eigen::Infinity>());
    return norm;
  }

  // The poses and points after the step (the poses kept orthonormal, as Se3Manifold::Plus does).
  void apply(const Step& step, std::vector<SE3>& poses, std::vector<Eigen::Vector3d>& points) const {
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (variable_[i] != kNotOptimised) {
        poses[i] = block_to_pose(pose_to_block(se3_exp(step.pose[variable_[i]]) * poses[i]).data());
      }
    }
    for (std::size_t j = 0; j < points.size(); ++j) points[j] += step.point[j];
  }

  // The norms Ceres's parameter tolerance compares: the step's and the parameters'.
  std::pair<double, double> norms(const Step& step, const std::vector<SE3>& poses,
                                  const std::vector<Eigen::Vector3d>& points) const {
    double step_norm = 0.0, parameter_norm = 0.0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (variable_[i] == kNotOptimised) continue;
      step_norm += step.pose[variable_[i]].squaredNorm();
      parameter_norm += pose_to_block(poses[i]).squaredNorm();
    }
    for (std::size_t j = 0; j < points.size(); ++j) {
      if (by_point_start_[j] == by_point_start_[j + 1]) continue;  // not in the pass
      step_norm += step.point[j].squaredNorm();
      parameter_norm += points[j].squaredNorm();
    }
    return {std::sqrt(step_norm), std::sqrt(parameter_norm)};
  }

 private:
  static Eigen::Index block(std::size_t a) { return static_cast<Eigen::Index>(kPoseTangent * a); }
  std::size_t pose_of(std::size_t o) const { return variable_[observations_[o].pose]; }

  template <int kRows>
  bool add(std::size_t o, const std::vector<SE3>& poses, const std::vector<Eigen::Vector3d>& points, double threshold,
           double& cost, Normals* n) const {
    const BaObservation& observation = observations_[o];
    const SE3& T = poses[observation.pose];
    Eigen::Matrix<double, kRows, 1> r;
    Eigen::Matrix<double, kRows, kPoseTangent> J_pose;
    Eigen::Matrix<double, kRows, 3> J_point;
    const std::size_t a = pose_of(o);
    const bool pose_jacobian = n && a != kNotOptimised;
    if (!tangent_residual<kRows>(T.linear(), T.translation(), points[observation.point], observation.measurement,
                                 model_, r, pose_jacobian ? &J_pose : nullptr, n ? &J_point : nullptr)) {
      return false;
    }
    const Robust robust = huber(r.squaredNorm(), threshold);
    cost += robust.rho;
    if (!n) return true;
    const std::size_t j = observation.point;
    n->V[j].noalias() += robust.weight * J_point.transpose() * J_point;
    n->g_point[j].noalias() += robust.weight * J_point.transpose() * r;
    if (pose_jacobian) {
      n->U[a].noalias() += robust.weight * J_pose.transpose() * J_pose;
      n->g_pose[a].noalias() += robust.weight * J_pose.transpose() * r;
      n->W[o].noalias() = robust.weight * J_pose.transpose() * J_point;
    }
    return true;
  }

  const std::vector<BaObservation>& observations_;
  const std::vector<bool>& used_;
  const ProjectionModel& model_;
  const BaPassSettings& settings_;
  std::vector<std::size_t> variable_;  // per pose: its index among the optimised, or kNotOptimised
  std::size_t optimised_ = 0;
  std::vector<std::size_t> by_point_start_, by_point_;
};

}  // namespace

BaPassStats schur_ba_pass(std::vector<SE3>& poses, const std::vector<bool>& fixed, std::vector<Eigen::Vector3d>& points,
                          const std::vector<BaObservation>& observations, const std::vector<bool>& outlier,
                          const ProjectionModel& model, const BaPassSettings& settings, const std::atomic<bool>* stop) {
  BaPassStats stats;
  std::vector<bool> used(observations.size(), false);
  for (std::size_t o = 0; o < observations.size(); ++o) {
    const SE3& T = poses[observations[o].pose];
    used[o] = !outlier[o] && (T * points[observations[o].point]).z() >= kMinResidualDepth;
  }
  const WindowProblem problem(fixed, points.size(), observations, used, model, settings);
  Normals normals;
  std::optional<double> cost = problem.evaluate(poses, points, &normals);
  stats.initial_cost = stats.final_cost = cost.value_or(0.0);
  if (!cost) return stats;  // cannot happen: the pass leaves out points behind the camera
  TrustRegionRadius region;
  Step step;
  std::vector<SE3> candidate_poses;
  std::vector<Eigen::Vector3d> candidate_points;
  for (int iteration = 0; iteration < settings.max_iterations; ++iteration) {
    if (stop && stop->load()) return stats;
    if (problem.gradient_max_norm(normals) <= TrustRegion::kGradientTolerance) {
      stats.converged = true;
      return stats;
    }
    ++stats.iterations;
    if (!problem.solve(normals, region.radius(), step)) {
      region.reject();
      continue;
    }
    const double predicted = problem.predicted_decrease(normals, step);
    candidate_poses = poses;
    candidate_points = points;
    problem.apply(step, candidate_poses, candidate_points);
    const std::optional<double> candidate_cost = problem.evaluate(candidate_poses, candidate_points, nullptr);
    const double relative = candidate_cost && predicted > 0.0 ? (*cost - *candidate_cost) / predicted : -1.0;
    if (relative < TrustRegion::kMinRelativeDecrease) {
      region.reject();
      continue;
    }
    const auto [step_norm, parameter_norm] = problem.norms(step, poses, points);
    const double decrease = *cost - *candidate_cost;
    poses.swap(candidate_poses);
    points.swap(candidate_points);
    cost = candidate_cost;
    stats.final_cost = *cost;
    region.accept(relative);
    if (step_norm <= TrustRegion::kParameterTolerance * (parameter_norm + TrustRegion::kParameterTolerance) ||
        decrease <= TrustRegion::kFunctionTolerance * (*cost + decrease)) {
      stats.converged = true;
      return stats;
    }
    cost = problem.evaluate(poses, points, &normals);
  }
  return stats;
}

}  // namespace sp
