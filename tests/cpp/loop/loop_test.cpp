#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "loop/pose_graph.h"
#include "loop/similarity.h"
#include "support/error_of.h"

namespace sp {
namespace {

const ProjectionModel kModel{525.0, 525.0, 319.5, 239.5, 0.0};

SE3 pose(double yaw, const Eigen::Vector3d& t) {
  SE3 T = SE3::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = t;
  return T;
}

Eigen::Vector2d project(const Eigen::Vector3d& p) {
  return {kModel.fx * p.x() / p.z() + kModel.cx, kModel.fy * p.y() / p.z() + kModel.cy};
}

// Points in front of camera b, seen by camera a through S_ab; every second pair is an outlier (a's
// side replaced by an unrelated point in front of a).
std::vector<PointPair> pairs_with_outliers(const Similarity& S_ab, std::size_t count, std::mt19937& random) {
  std::uniform_real_distribution<double> xy(-1.5, 1.5), z(1.5, 5.0);
  std::vector<PointPair> pairs;
  while (pairs.size() < count) {
    PointPair p;
    p.b = Eigen::Vector3d(xy(random), xy(random), z(random));
    p.a = S_ab * p.b;
    if (p.a.z() < 0.5) continue;
    if (pairs.size() % 2 == 1) p.a = Eigen::Vector3d(xy(random), xy(random), z(random));
    p.uv_a = project(p.a);
    p.uv_b = project(p.b);
    pairs.push_back(p);
  }
  return pairs;
}

TEST(Similarity, ComposesAndInverts) {
  Similarity S;
  S.scale = 1.7;
  S.R = pose(0.4, Eigen::Vector3d::Zero()).rotation();
  S.t = Eigen::Vector3d(0.2, -0.1, 0.3);
  const Eigen::Vector3d x(0.5, 1.0, 2.0);
  EXPECT_LT(((S.inverse() * S) * x - x).norm(), 1e-12);
  EXPECT_LT((S * (S.inverse() * x) - x).norm(), 1e-12);
  EXPECT_LT(((S * S) * x - S * (S * x)).norm(), 1e-12);
}

TEST(Similarity, AlignRecoversAnExactTransform) {
  std::mt19937 random(3);
  Similarity truth;
  truth.scale = 0.8;
  truth.R = pose(0.3, Eigen::Vector3d::Zero()).rotation();
  truth.t = Eigen::Vector3d(0.1, 0.2, -0.3);
  std::vector<PointPair> pairs = pairs_with_outliers(truth, 20, random);
  std::vector<PointPair> inliers;
  for (std::size_t i = 0; i < pairs.size(); i += 2) inliers.push_back(pairs[i]);
  const Similarity S = align(inliers, false);
  EXPECT_NEAR(S.scale, 0.8, 1e-9);
  EXPECT_LT((S.R - truth.R).norm(), 1e-9);
  EXPECT_LT((S.t - truth.t).norm(), 1e-9);
  EXPECT_NE(testing::error_of([&] { align({inliers[0], inliers[1]}, true); }), "no error");
}

TEST(Similarity, RansacRecoversARigidTransformFromHalfOutliers) {
  std::mt19937 random(7);
  const Similarity truth = Similarity::from(pose(0.25, Eigen::Vector3d(0.4, -0.05, 0.3)));
  const std::vector<PointPair> pairs = pairs_with_outliers(truth, 200, random);
  const SimilarityEstimate estimate = estimate_similarity(pairs, kModel);
  ASSERT_TRUE(estimate.found);
  EXPECT_DOUBLE_EQ(estimate.S_ab.scale, 1.0);
  EXPECT_LT((estimate.S_ab.R - truth.R).norm(), 1e-6);
  EXPECT_LT((estimate.S_ab.t - truth.t).norm(), 1e-6);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) wrong += estimate.inlier[i] != (i % 2 == 0) ? 1 : 0;
  EXPECT_LE(wrong, 2u);  // an outlier may land on the truth by chance
  EXPECT_GE(estimate.inliers, 99u);
}

TEST(Similarity, RansacRecoversScaleWhenNotFixed) {
  std::mt19937 random(11);
  Similarity truth = Similarity::from(pose(-0.2, Eigen::Vector3d(0.1, 0.0, 0.2)));
  truth.scale = 1.3;
  const std::vector<PointPair> pairs = pairs_with_outliers(truth, 200, random);
  SimilarityRansacOptions options;
  options.fix_scale = false;
  const SimilarityEstimate estimate = estimate_similarity(pairs, kModel, options);
  ASSERT_TRUE(estimate.found);
  EXPECT_NEAR(estimate.S_ab.scale, 1.3, 1e-6);
  // With the scale fixed the same pairs cannot all be explained.
  const SimilarityEstimate rigid = estimate_similarity(pairs, kModel);
  EXPECT_LT(rigid.inliers, estimate.inliers);
}

TEST(Similarity, RansacFindsNothingInPureNoise) {
  std::mt19937 random(5);
  std::uniform_real_distribution<double> xy(-1.5, 1.5), z(1.5, 5.0);
  std::vector<PointPair> pairs;
  for (int i = 0; i < 100; ++i) {
    PointPair p;
    p.a = Eigen::Vector3d(xy(random), xy(random), z(random));
    p.b = Eigen::Vector3d(xy(random), xy(random), z(random));
    p.uv_a = project(p.a);
    p.uv_b = project(p.b);
    pairs.push_back(p);
  }
  EXPECT_FALSE(estimate_similarity(pairs, kModel).found);
}

// A loop of poses on a circle (camera looking along the tangent), odometry with a small bias in
// yaw per step: the chained estimate drifts; a loop edge from the last pose to the first pulls
// it back.
struct DriftedLoop {
  std::vector<SE3> truth, drifted;
  std::vector<PoseGraphEdge> odometry;
};

DriftedLoop drifted_loop(int count) {
  DriftedLoop loop;
  const double radius = 3.0;
  for (int i = 0; i < count; ++i) {
    const double a = 2.0 * M_PI * i / count;
    const SE3 T_wc = pose(-a, Eigen::Vector3d(radius * std::sin(a), 0.0, radius * std::cos(a)));
    loop.truth.push_back(T_wc.inverse());
  }
  const SE3 bias = pose(0.01, Eigen::Vector3d(0.01, 0.0, 0.0));
  loop.drifted.push_back(loop.truth[0]);
  for (int i = 1; i < count; ++i) {
    const SE3 measured = bias * relative_pose(loop.truth[i], loop.truth[i - 1]);
    loop.odometry.push_back({static_cast<std::size_t>(i), static_cast<std::size_t>(i - 1), measured});
    loop.drifted.push_back(measured * loop.drifted.back());  // T_iw = T_i,i-1 T_i-1,w
  }
  return loop;
}

double largest_error(const std::vector<SE3>& a, const std::vector<SE3>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, (a[i].inverse().translation() - b[i].inverse().translation()).norm());
  return worst;
}

TEST(PoseGraph, ALoopEdgeRestoresADriftedLoop) {
  const DriftedLoop loop = drifted_loop(40);
  const double drift = largest_error(loop.drifted, loop.truth);
  ASSERT_GT(drift, 0.5);
  std::vector<bool> fixed(loop.truth.size(), false);
  fixed[0] = true;
  std::vector<PoseGraphEdge> edges = loop.odometry;
  const std::size_t last = loop.truth.size() - 1;
  edges.push_back({last, 0, relative_pose(loop.truth[last], loop.truth[0])});
  const PoseGraphResult result = optimise_pose_graph(loop.drifted, fixed, edges);
  EXPECT_LT(result.final_cost, 0.01 * result.initial_cost);  // the bias stays in the odometry edges
  // The odometry's bias stays in every edge, so the loop is not exact; the gap closes.
  EXPECT_LT(largest_error(result.poses, loop.truth), 0.15 * drift);
  EXPECT_LT((result.poses[last] * loop.truth[last].inverse()).translation().norm(), 0.05);
  EXPECT_LT((result.poses[0].translation() - loop.truth[0].translation()).norm(), 1e-12);  // fixed

  // Without the loop edge nothing pulls the chain back.
  const PoseGraphResult open = optimise_pose_graph(loop.drifted, fixed, loop.odometry);
  EXPECT_GT(largest_error(open.poses, loop.truth), 0.9 * drift);
}

TEST(PoseGraph, ConsistentPosesCostNothingAndBadEdgesAreNamed) {
  const DriftedLoop loop = drifted_loop(8);
  std::vector<PoseGraphEdge> edges;
  for (std::size_t i = 1; i < loop.truth.size(); ++i)
    edges.push_back({i, i - 1, relative_pose(loop.truth[i], loop.truth[i - 1])});
  std::vector<bool> fixed(loop.truth.size(), false);
  fixed[0] = true;
  const PoseGraphResult result = optimise_pose_graph(loop.truth, fixed, edges);
  EXPECT_LT(result.initial_cost, 1e-20);
  EXPECT_LT(largest_error(result.poses, loop.truth), 1e-9);
  edges.push_back({0, 99, SE3::Identity()});
  EXPECT_NE(testing::error_of([&] { optimise_pose_graph(loop.truth, fixed, edges); }).find("(0, 99)"),
            std::string::npos);
}

}  // namespace
}  // namespace sp
