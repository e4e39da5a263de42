#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "optim/bundle_adjustment.h"
#include "optim/pose_optimizer.h"
#include "optim/pose_prior.h"
#include "optim/reprojection.h"
#include "optim/triangulation.h"
#include "support/ceres_pose_reference.h"

namespace sp {
namespace {

const ProjectionModel kModel{525.0, 520.0, 319.5, 239.5, 525.0 * 0.08};
constexpr double kStep = 1e-6;

SE3 some_pose() {
  return se3_from_translation_quaternion({0.3, -0.2, 0.5}, Eigen::Quaterniond(0.96, 0.12, -0.2, 0.15));
}

// Numeric Jacobian of a cost function with respect to its pose block, in the tangent space of
// Se3Manifold (perturb with Plus), and with respect to the point block when it has one.
template <int kRows>
void expect_jacobians_match(const ceres::CostFunction& cost, PoseBlock pose, Eigen::Vector3d point, bool has_point) {
  double* parameters[2] = {pose.data(), point.data()};
  Eigen::Matrix<double, kRows, kPoseAmbient, Eigen::RowMajor> J_pose_ambient;
  Eigen::Matrix<double, kRows, 3, Eigen::RowMajor> J_point;
  double* jacobians[2] = {J_pose_ambient.data(), J_point.data()};
  Eigen::Matrix<double, kRows, 1> r0;
  ASSERT_TRUE(cost.Evaluate(parameters, r0.data(), jacobians));
  const Se3Manifold manifold;
  Eigen::Matrix<double, kPoseAmbient, kPoseTangent, Eigen::RowMajor> plus_jacobian;
  manifold.PlusJacobian(pose.data(), plus_jacobian.data());
  const Eigen::Matrix<double, kRows, kPoseTangent> analytic = J_pose_ambient * plus_jacobian;
  for (int k = 0; k < kPoseTangent; ++k) {
    Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
    PoseBlock plus, minus;
    delta(k) = kStep;
    manifold.Plus(pose.data(), delta.data(), plus.data());
    delta(k) = -kStep;
    manifold.Plus(pose.data(), delta.data(), minus.data());
    Eigen::Matrix<double, kRows, 1> r_plus, r_minus;
    double* p_plus[2] = {plus.data(), point.data()};
    double* p_minus[2] = {minus.data(), point.data()};
    cost.Evaluate(p_plus, r_plus.data(), nullptr);
    cost.Evaluate(p_minus, r_minus.data(), nullptr);
    const Eigen::Matrix<double, kRows, 1> numeric = (r_plus - r_minus) / (2 * kStep);
    EXPECT_LT((numeric - analytic.col(k)).norm(), 1e-5 * std::max(1.0, numeric.norm())) << "pose column " << k;
  }
  if (!has_point) return;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d plus = point, minus = point;
    plus(k) += kStep;
    minus(k) -= kStep;
    Eigen::Matrix<double, kRows, 1> r_plus, r_minus;
    double* p_plus[2] = {pose.data(), plus.data()};
    double* p_minus[2] = {pose.data(), minus.data()};
    cost.Evaluate(p_plus, r_plus.data(), nullptr);
    cost.Evaluate(p_minus, r_minus.data(), nullptr);
    const Eigen::Matrix<double, kRows, 1> numeric = (r_plus - r_minus) / (2 * kStep);
    EXPECT_LT((numeric - J_point.col(k)).norm(), 1e-5 * std::max(1.0, numeric.norm())) << "point column " << k;
  }
}

TEST(Residuals, AnalyticJacobiansMatchNumericDifferentiation) {
  const PoseBlock pose = pose_to_block(some_pose());
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> xy(-1.5, 1.5), z(1.0, 6.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d point_c(xy(rng), xy(rng), z(rng));
    const Eigen::Vector3d point = some_pose().inverse() * point_c;
    Measurement mono{{300.0, 200.0}, -1.0, 1.2};
    Measurement stereo{{300.0, 200.0}, 280.0, 1.44};
    expect_jacobians_match<2>(MonoResidual(kModel, mono), pose, point, true);
    expect_jacobians_match<3>(StereoResidual(kModel, stereo), pose, point, true);
    expect_jacobians_match<2>(MonoPoseResidual(kModel, mono, point), pose, point, false);
    expect_jacobians_match<3>(StereoPoseResidual(kModel, stereo, point), pose, point, false);
  }
}

TEST(Residuals, ZeroAtTheTrueProjectionAndInvalidBehindTheCamera) {
  const SE3 T = some_pose();
  const Eigen::Vector3d point = T.inverse() * Eigen::Vector3d(0.2, -0.1, 2.0);
  double predicted[3];
  project(kModel, T * point, 3, predicted, nullptr);
  const StereoPoseResidual cost(kModel, Measurement{{predicted[0], predicted[1]}, predicted[2], 1.0}, point);
  PoseBlock pose = pose_to_block(T);
  const double* parameters[1] = {pose.data()};
  double residual[3];
  ASSERT_TRUE(cost.Evaluate(parameters, residual, nullptr));
  EXPECT_NEAR(Eigen::Vector3d(residual[0], residual[1], residual[2]).norm(), 0.0, 1e-9);
  const Eigen::Vector3d behind = T.inverse() * Eigen::Vector3d(0.0, 0.0, -1.0);
  EXPECT_FALSE(StereoPoseResidual(kModel, Measurement{}, behind).Evaluate(parameters, residual, nullptr));
}

struct Scene {
  SE3 truth;
  std::vector<PoseObservation> observations;
  std::vector<bool> is_outlier;
};

Scene noisy_scene(double noise_px, double outlier_fraction, bool stereo) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-2.0, 2.0), z(1.0, 8.0), uniform(0.0, 1.0), pixel(0.0, 640.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  Scene scene{some_pose(), {}, {}};
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p_c(xy(rng), xy(rng), z(rng));
    double predicted[3];
    project(kModel, p_c, 3, predicted, nullptr);
    const bool outlier = uniform(rng) < outlier_fraction;
    Measurement m{
        {predicted[0] + noise(rng), predicted[1] + noise(rng)}, stereo ? predicted[2] + noise(rng) : -1.0, 1.0};
    if (outlier) {
      m.uv = {pixel(rng), pixel(rng) * 0.75};
      if (stereo) m.right_u = m.uv.x() - 20.0;
    }
    scene.observations.push_back({scene.truth.inverse() * p_c, m});
    scene.is_outlier.push_back(outlier);
  }
  return scene;
}

void expect_recovers_pose(bool stereo) {
  const Scene scene = noisy_scene(1.0, 0.2, stereo);
  const SE3 start =
      se3_exp((Eigen::Matrix<double, 6, 1>() << 0.05, -0.03, 0.04, 0.1, -0.08, 0.12).finished()) * scene.truth;
  const PoseResult result = optimize_pose(start, scene.observations, kModel);
  const SE3 error = result.T_cw * scene.truth.inverse();
  EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 0.1);
  EXPECT_LT(error.translation().norm(), 0.01);
  int agreed = 0;
  for (std::size_t i = 0; i < scene.observations.size(); ++i) agreed += result.inlier[i] == !scene.is_outlier[i];
  EXPECT_GT(agreed, 0.95 * scene.observations.size());
}

TEST(PoseOptimizer, RecoversThePoseFromStereoMeasurementsWithOutliers) { expect_recovers_pose(true); }
TEST(PoseOptimizer, RecoversThePoseFromMonoMeasurementsWithOutliers) { expect_recovers_pose(false); }

TEST(PoseOptimizer, RejectsAnEmptyProblem) { EXPECT_THROW(optimize_pose(SE3::Identity(), {}, kModel), Error); }

double rotation_deg(const SE3& a, const SE3& b) {
  return Eigen::AngleAxisd((a * b.inverse()).linear()).angle() * 180.0 / M_PI;
}

// Half the robust cost of one round at T (Ceres's own evaluation: Huber on every observation, the prior).
double robust_cost(const SE3& T, const std::vector<PoseObservation>& observations, const PosePrior& prior) {
  ceres::Problem problem;
  PoseBlock block = pose_to_block(T);
  problem.AddParameterBlock(block.data(), kPoseAmbient, new Se3Manifold);
  for (const PoseObservation& o : observations) {
    const bool stereo = o.measurement.stereo();
    ceres::CostFunction* cost =
        stereo ? static_cast<ceres::CostFunction*>(new StereoPoseResidual(kModel, o.measurement, o.point_w))
               : new MonoPoseResidual(kModel, o.measurement, o.point_w);
    problem.AddResidualBlock(cost, new ceres::HuberLoss(std::sqrt(stereo ? kChi2Stereo95 : kChi2Mono95)), block.data());
  }
  problem.AddResidualBlock(new PosePriorResidual(prior), nullptr, block.data());
  double cost = 0.0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  return cost;
}

// The dense solver against the Ceres solve it replaced, on the same problems (20 % outliers,
// stereo, mono and mixed measurements): the tracking schedule ends on the same pose and inliers;
// one robust round with a prior (the loss on the outliers decides the result) ends at least as
// low on the cost as Ceres, which stops earlier on its function tolerance, and within 1e-3 deg
// and 0.1 mm of it.
TEST(PoseOptimizer, FindsTheMinimumCeresFinds) {
  for (const bool stereo : {true, false}) {
    Scene scene = noisy_scene(1.0, 0.2, stereo);
    if (stereo) {
      for (std::size_t i = 0; i < scene.observations.size(); i += 3) scene.observations[i].measurement.right_u = -1.0;
    }
    const SE3 start =
        se3_exp((Eigen::Matrix<double, 6, 1>() << 0.02, -0.01, 0.015, 0.05, -0.04, 0.03).finished()) * scene.truth;
    SCOPED_TRACE(::testing::Message() << "stereo " << stereo);
    const PoseResult ours = optimize_pose(start, scene.observations, kModel);
    const PoseResult ceres = reference::optimize_pose_with_ceres(start, scene.observations, kModel);
    EXPECT_LT(rotation_deg(ours.T_cw, ceres.T_cw), 1e-5);
    EXPECT_LT((ours.T_cw.translation() - ceres.T_cw.translation()).norm(), 1e-6);
    EXPECT_EQ(ours.inlier, ceres.inlier);

    PoseOptimizerOptions one_robust_round;
    one_robust_round.rounds = 1;
    one_robust_round.robust_last_round = true;
    const PosePrior prior{start, 1.0 * M_PI / 180.0, 0.02};
    const PoseResult ours_robust = optimize_pose(start, scene.observations, kModel, one_robust_round, &prior);
    const PoseResult ceres_robust =
        reference::optimize_pose_with_ceres(start, scene.observations, kModel, one_robust_round, &prior);
    EXPECT_LE(robust_cost(ours_robust.T_cw, scene.observations, prior),
              robust_cost(ceres_robust.T_cw, scene.observations, prior) + 1e-9);
    EXPECT_LT(rotation_deg(ours_robust.T_cw, ceres_robust.T_cw), 1e-3);
    EXPECT_LT((ours_robust.T_cw.translation() - ceres_robust.T_cw.translation()).norm(), 1e-4);
  }
}

// A start from which one point lies behind the camera: that point is an outlier, the others
// still fix the pose (Ceres's round failed outright there and left the start pose).
TEST(PoseOptimizer, LeavesOutAPointBehindTheCamera) {
  Scene scene = noisy_scene(0.5, 0.0, true);
  scene.observations[0].point_w = scene.truth.inverse() * Eigen::Vector3d(0.1, 0.1, -2.0);
  const SE3 start =
      se3_exp((Eigen::Matrix<double, 6, 1>() << 0.01, 0.01, -0.01, 0.02, 0.02, -0.02).finished()) * scene.truth;
  const PoseResult result = optimize_pose(start, scene.observations, kModel);
  EXPECT_FALSE(result.inlier[0]);
  EXPECT_LT(rotation_deg(result.T_cw, scene.truth), 0.05);
  EXPECT_LT((result.T_cw.translation() - scene.truth.translation()).norm(), 0.005);
}

// An extrapolated start whose rotation is no longer orthonormal comes back as a rotation.
TEST(PoseOptimizer, ReturnsAnOrthonormalRotation) {
  const Scene scene = noisy_scene(0.5, 0.0, true);
  SE3 start = scene.truth;
  start.linear() *= 1.01;
  const PoseResult result = optimize_pose(start, scene.observations, kModel);
  const Eigen::Matrix3d R = result.T_cw.linear();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(PosePrior, AnalyticJacobianMatchesNumericDifferentiation) {
  const SE3 predicted = some_pose();
  for (const double size : {0.0, 0.02, 0.2}) {  // at, near and away from the prediction
    const SE3 pose =
        se3_exp((Eigen::Matrix<double, 6, 1>() << size, -size, 0.5 * size, 2 * size, size, -size).finished()) *
        predicted;
    const PosePriorResidual residual(PosePrior{predicted, 0.02, 0.01});
    SCOPED_TRACE(size);
    expect_jacobians_match<6>(residual, pose_to_block(pose), Eigen::Vector3d::Zero(), false);
    PoseBlock block = pose_to_block(pose);
    double* parameters[1] = {block.data()};
    Eigen::Matrix<double, 6, 1> r0;
    ASSERT_TRUE(residual.Evaluate(parameters, r0.data(), nullptr));
    if (size == 0.0) {
      EXPECT_LT(r0.norm(), 1e-12);
    }
  }
  EXPECT_THROW(PosePriorResidual(PosePrior{predicted, 0.0, 0.01}), Error);
}

// Points on one fronto-parallel plane seen by a mono camera: rotating about the vertical axis
// and moving sideways by depth x angle shift the image points almost alike, so noise moves the
// pose along that direction; a prior at the true pose holds it, a vanishing one changes nothing.
TEST(PosePrior, HoldsAPoseThatTheImagePointsLeaveLooselyDetermined) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-0.4, 0.4);
  std::normal_distribution<double> noise(0.0, 2.0);
  const SE3 truth = some_pose();
  std::vector<PoseObservation> observations;
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d p_c(xy(rng), xy(rng), 3.0);
    double predicted[2];
    project(kModel, p_c, 2, predicted, nullptr);
    observations.push_back(
        {truth.inverse() * p_c, {{predicted[0] + noise(rng), predicted[1] + noise(rng)}, -1.0, 1.0}});
  }
  const auto error_m = [&](const PoseResult& r) {
    return (r.T_cw.inverse().translation() - truth.inverse().translation()).norm();
  };
  const PoseResult free = optimize_pose(truth, observations, kModel);
  const PosePrior tight{truth, 0.5 * M_PI / 180.0, 0.005};
  const PoseResult held = optimize_pose(truth, observations, kModel, PoseOptimizerOptions{}, &tight);
  EXPECT_GT(error_m(free), 0.03);  // the ambiguity is real here
  EXPECT_LT(error_m(held), 0.5 * error_m(free));
  const PosePrior vanishing{truth, 1e6, 1e6};
  const PoseResult same = optimize_pose(truth, observations, kModel, PoseOptimizerOptions{}, &vanishing);
  EXPECT_LT((same.T_cw.translation() - free.T_cw.translation()).norm(), 1e-6);
}

TEST(Triangulation, RecoversPointsWithinNoise) {
  const SE3 T1 = SE3::Identity();
  const SE3 T2 = se3_from_translation_quaternion({-0.3, 0.02, 0.05},
                                                 Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY())));
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> xy(-1.0, 1.0), z(2.0, 5.0);
  std::normal_distribution<double> noise(0.0, 0.5 / kModel.fx);  // half a pixel
  double worst_exact = 0.0, total_noisy = 0.0;
  const int count = 200;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d X(xy(rng), xy(rng), z(rng));
    const Eigen::Vector3d p1 = T1 * X, p2 = T2 * X;
    const Eigen::Vector2d x1 = p1.head<2>() / p1.z(), x2 = p2.head<2>() / p2.z();
    const auto exact = triangulate(T1, T2, x1, x2);
    ASSERT_TRUE(exact.has_value());
    worst_exact = std::max(worst_exact, (*exact - X).norm());
    const auto noisy =
        triangulate(T1, T2, x1 + Eigen::Vector2d(noise(rng), noise(rng)), x2 + Eigen::Vector2d(noise(rng), noise(rng)));
    ASSERT_TRUE(noisy.has_value());
    total_noisy += (*noisy - X).norm() / X.z();
  }
  EXPECT_LT(worst_exact, 1e-9);
  EXPECT_LT(total_noisy / count, 0.02);  // depth error from 0.5 px noise over a 0.3 m baseline
  // A camera turned round sees the point behind it: no triangulation.
  const SE3 backwards = se3_from_translation_quaternion(
      {0.3, 0.0, 0.0}, Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())));
  const Eigen::Vector3d ahead(0.1, 0.0, 3.0), seen_back = backwards * ahead;
  EXPECT_FALSE(triangulate(T1, backwards, ahead.head<2>() / ahead.z(), seen_back.head<2>() / seen_back.z()));
  EXPECT_GT(parallax_cosine(T1, T2, Eigen::Vector3d(0, 0, 100)), 0.99999);
}

// Five keyframes (two fixed: the gauge) seeing 200 points, half with depth, 0.5 px noise, a few
// gross outliers; the free keyframes 2 cm / ~1 deg off, the points 5 cm.
struct BaScene {
  std::vector<SE3> truth;
  std::vector<Eigen::Vector3d> points_truth, points_start;
  std::vector<BaObservation> observations;
  std::vector<BaPose> poses;
};

BaScene perturbed_scene() {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> xy(-2.0, 2.0), z(3.0, 7.0);
  std::normal_distribution<double> pixel_noise(0.0, 0.5), pose_noise(0.0, 0.02), point_noise(0.0, 0.05);
  constexpr int kKeyframes = 5;
  BaScene scene;
  for (int k = 0; k < kKeyframes; ++k) {
    scene.truth.push_back(se3_from_translation_quaternion(
        {-0.15 * k, 0.02 * k, 0.0}, Eigen::Quaterniond(Eigen::AngleAxisd(0.03 * k, Eigen::Vector3d::UnitY()))));
  }
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d X(xy(rng), xy(rng), z(rng));
    scene.points_truth.push_back(X);
    scene.points_start.push_back(X + Eigen::Vector3d(point_noise(rng), point_noise(rng), point_noise(rng)));
    for (std::size_t k = 0; k < scene.truth.size(); ++k) {
      double predicted[3];
      project(kModel, scene.truth[k] * X, 3, predicted, nullptr);
      const bool stereo = i % 2 == 0;
      Measurement m{{predicted[0] + pixel_noise(rng), predicted[1] + pixel_noise(rng)},
                    stereo ? predicted[2] + pixel_noise(rng) : -1.0,
                    1.0};
      if (i % 37 == 0 && k == 3) m.uv += Eigen::Vector2d(40.0, -30.0);  // a few gross outliers
      scene.observations.push_back({k, static_cast<std::size_t>(i), m});
    }
  }
  for (std::size_t k = 0; k < scene.truth.size(); ++k) {
    const SE3 noisy = se3_exp((Eigen::Matrix<double, 6, 1>() << pose_noise(rng), pose_noise(rng), pose_noise(rng),
                               pose_noise(rng), pose_noise(rng), pose_noise(rng))
                                  .finished()) *
                      scene.truth[k];
    scene.poses.push_back({k < 2 ? scene.truth[k] : noisy, k < 2});  // two fixed keyframes anchor the gauge
  }
  return scene;
}

BaOptions with_ceres() {
  BaOptions options;
  options.dense_max_poses = 0;
  return options;
}

// Our window solver (optim/schur_ba.h) against Ceres's on the same problem, under local BA's
// schedule: the same start cost, an end cost at least as low, the same outliers, and the same
// minimum up to where the two stop on Ceres's function tolerance (a relative decrease below 1e-6:
// Ceres after 5 iterations here, ours after 7 at a cost lower by 1e-8 of it; poses within 1e-4
// deg and 1e-5 m of each other, points within 0.1 mm).
TEST(BundleAdjustment, TheWindowSolverFindsTheMinimumCeresFinds) {
  const BaScene scene = perturbed_scene();
  const BaResult ours = bundle_adjust(scene.poses, scene.points_start, scene.observations, kModel);
  const BaResult ceres = bundle_adjust(scene.poses, scene.points_start, scene.observations, kModel, with_ceres());
  EXPECT_NEAR(ours.stats.initial_cost, ceres.stats.initial_cost, 1e-9 * ceres.stats.initial_cost);
  EXPECT_LE(ours.stats.final_cost, ceres.stats.final_cost * (1.0 + 1e-6));
  EXPECT_TRUE(ours.stats.converged);
  for (std::size_t k = 0; k < scene.poses.size(); ++k) {
    EXPECT_LT((ours.poses[k].translation() - ceres.poses[k].translation()).norm(), 2e-5) << k;
    EXPECT_LT(rotation_deg(ours.poses[k], ceres.poses[k]), 3e-4) << k;
  }
  double largest = 0.0;
  for (std::size_t i = 0; i < scene.points_start.size(); ++i) {
    largest = std::max(largest, (ours.points[i] - ceres.points[i]).norm());
  }
  EXPECT_LT(largest, 2e-4);
  EXPECT_EQ(ours.outlier, ceres.outlier);
}

// A point behind a camera at the start leaves the pass (an outlier) instead of failing it.
TEST(BundleAdjustment, TheWindowSolverLeavesOutAPointBehindTheCamera) {
  BaScene scene = perturbed_scene();
  scene.points_start[5] = Eigen::Vector3d(0.0, 0.0, -3.0);
  const BaResult result = bundle_adjust(scene.poses, scene.points_start, scene.observations, kModel);
  for (std::size_t o = 0; o < scene.observations.size(); ++o) {
    if (scene.observations[o].point == 5) {
      EXPECT_TRUE(result.outlier[o]) << o;
    }
  }
  for (std::size_t k = 2; k < scene.truth.size(); ++k) {
    EXPECT_LT((result.poses[k].translation() - scene.truth[k].translation()).norm(), 0.01) << k;
  }
}

TEST(BundleAdjustment, PerturbedScenePullsBackToTheTruth) {
  const BaScene scene = perturbed_scene();
  const auto& [truth, points_truth, points_start, observations, poses] = scene;
  const BaResult result = bundle_adjust(poses, points_start, observations, kModel);
  for (std::size_t k = 2; k < truth.size(); ++k) {
    EXPECT_LT((result.poses[k].translation() - truth[k].translation()).norm(), 0.01) << k;
  }
  double before = 0.0, after = 0.0;
  for (std::size_t i = 0; i < points_truth.size(); ++i) {
    before += (points_start[i] - points_truth[i]).norm();
    after += (result.points[i] - points_truth[i]).norm();
  }
  // Points end at the triangulation noise of 0.5 px over these baselines (~4 cm at 3-7 m), from
  // 5 cm per axis of perturbation.
  EXPECT_LT(after, 0.6 * before);
  int flagged = 0;
  for (std::size_t i = 0; i < observations.size(); ++i) flagged += result.outlier[i] ? 1 : 0;
  EXPECT_GE(flagged, 6);
  EXPECT_LE(flagged, 30);
  // The solver's account: both passes converged within the default caps, and the cost fell.
  EXPECT_TRUE(result.stats.converged);
  EXPECT_GT(result.stats.iterations, 0);
  EXPECT_LE(result.stats.iterations, BaOptions{}.first_iterations + BaOptions{}.second_iterations);
  EXPECT_LT(result.stats.final_cost, result.stats.initial_cost);
  // One iteration per pass cannot converge from this start: reported, not hidden.
  BaOptions capped;
  capped.first_iterations = 1;
  capped.second_iterations = 1;
  const BaResult short_run = bundle_adjust(poses, points_start, observations, kModel, capped);
  EXPECT_FALSE(short_run.stats.converged);
  EXPECT_EQ(short_run.stats.iterations, 2);
}

}  // namespace
}  // namespace sp
