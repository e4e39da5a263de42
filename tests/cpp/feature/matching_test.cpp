#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"
#include "feature/matcher.h"
#include "feature/measurements.h"
#include "feature/stereo_matcher.h"
#include "support/images.h"

namespace sp {
namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr double kCorrectPx = 3.0;

PinholeCamera ideal(double fx = 525.0) {
  PinholeOptions k;
  k.fx = k.fy = fx;
  k.cx = kWidth / 2.0 - 0.5;
  k.cy = kHeight / 2.0 - 0.5;
  return PinholeCamera(k, kWidth, kHeight);
}

OrbExtractor extractor() { return OrbExtractor(OrbOptions{}, ideal()); }

cv::Mat homography() {
  cv::Mat H = cv::getRotationMatrix2D(cv::Point2f(kWidth / 2.0f, kHeight / 2.0f), 12.0, 1.15);
  cv::Mat full = cv::Mat::eye(3, 3, CV_64F);
  H.copyTo(full(cv::Rect(0, 0, 3, 2)));
  full.at<double>(0, 2) += 8.0;
  full.at<double>(2, 0) = 1e-5;  // a little perspective
  return full;
}

cv::Point2f apply(const cv::Mat& H, const cv::Point2f& p) {
  std::vector<cv::Point2f> in{p}, out;
  cv::perspectiveTransform(in, out, H);
  return out[0];
}

double correct_fraction(const std::vector<Match>& matches, const FeatureSet& a, const FeatureSet& b, const cv::Mat& H) {
  int correct = 0;
  for (const Match& m : matches) {
    correct += cv::norm(apply(H, a.keypoints[m.query].pt) - b.keypoints[m.train].pt) < kCorrectPx;
  }
  return matches.empty() ? 0.0 : static_cast<double>(correct) / matches.size();
}

struct HomographyPair {
  cv::Mat H;
  FeatureSet a, b;
};

const HomographyPair& pair() {
  static const HomographyPair p = [] {
    const cv::Mat image = testing::textured_image(cv::Size(kWidth, kHeight), 21);
    HomographyPair out{homography(), {}, {}};
    cv::Mat warped;
    cv::warpPerspective(image, warped, out.H, image.size());
    out.a = extractor().extract(image);
    out.b = extractor().extract(warped);
    return out;
  }();
  return p;
}

TEST(Matching, RatioTestAndRotationHistogramOnAKnownHomography) {
  const HomographyPair& p = pair();
  const std::vector<Match> ratio = match_ratio(p.a.descriptors, p.b.descriptors, 0.8);
  const std::vector<Match> consistent = filter_by_rotation(ratio, p.a.keypoints, p.b.keypoints);
  ASSERT_GT(consistent.size(), 150u);
  EXPECT_GE(correct_fraction(consistent, p.a, p.b, p.H), 0.9);
  EXPECT_LE(consistent.size(), ratio.size());
  std::vector<int> trains;
  for (const Match& m : ratio) trains.push_back(m.train);
  std::sort(trains.begin(), trains.end());
  EXPECT_EQ(std::adjacent_find(trains.begin(), trains.end()), trains.end());  // each train once
}

TEST(Matching, CrossCheckIsMutual) {
  const HomographyPair& p = pair();
  const std::vector<Match> matches = match_cross_check(p.a.descriptors, p.b.descriptors, kStrictDistance);
  ASSERT_GT(matches.size(), 150u);
  // Without a ratio test, repeated texture gives some wrong mutual matches (measured 74 % right).
  EXPECT_GE(correct_fraction(matches, p.a, p.b, p.H), 0.6);
  const std::vector<Match> back = match_cross_check(p.b.descriptors, p.a.descriptors, kStrictDistance);
  EXPECT_EQ(back.size(), matches.size());
}

TEST(Matching, RotationHistogramDropsInconsistentMatches) {
  std::vector<cv::KeyPoint> a(40), b(40);
  std::vector<Match> matches;
  for (int i = 0; i < 40; ++i) {
    a[i].angle = 10.0f * i;
    b[i].angle = a[i].angle + (i < 30 ? 45.0f : 90.0f + 25.0f * (i - 30));  // 30 agree, 10 scatter
    matches.push_back({i, i, 10});
  }
  const std::vector<Match> kept = filter_by_rotation(matches, a, b, 30, 1);
  EXPECT_EQ(kept.size(), 30u);
  std::vector<float> rotations;
  for (const Match& m : matches) rotations.push_back(b[m.train].angle - a[m.query].angle - 720.0f);  // any turn
  const std::vector<Match> same = filter_by_rotation(matches, rotations, 30, 1);
  ASSERT_EQ(same.size(), kept.size());
  for (std::size_t i = 0; i < same.size(); ++i) EXPECT_EQ(same[i].query, kept[i].query);
}

TEST(Matching, GridRadiusQueryEqualsBruteForce) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> x(0, kWidth), y(0, kHeight);
  std::vector<Eigen::Vector2d> points;
  std::vector<int> levels;
  for (int i = 0; i < 2000; ++i) {
    points.emplace_back(x(rng), y(rng));
    levels.push_back(i % 8);
  }
  const KeypointGrid grid(points, levels, cv::Size(kWidth, kHeight));
  for (int q = 0; q < 100; ++q) {
    const Eigen::Vector2d centre(x(rng), y(rng));
    const double radius = 5.0 + q;
    std::vector<int> expected;
    for (int i = 0; i < 2000; ++i) {
      if ((points[i] - centre).norm() <= radius && levels[i] >= 2 && levels[i] <= 4) expected.push_back(i);
    }
    EXPECT_EQ(grid.within(centre, radius, 2, 4), expected);
  }
}

TEST(Matching, SearchByProjectionFindsTheProjectedPoints) {
  const HomographyPair& p = pair();
  // "Map points": the first image's keypoints, projected into the second with the known H.
  std::vector<ProjectedPoint> points;
  std::vector<int> source;
  for (std::size_t i = 0; i < p.a.size(); ++i) {
    const cv::Point2f q = apply(p.H, p.a.keypoints[i].pt);
    if (q.x < 0 || q.y < 0 || q.x >= kWidth || q.y >= kHeight) continue;
    // 1.15x zoom: about one pyramid level finer in the second image.
    const int level = std::min(7, p.a.keypoints[i].octave + 1);
    points.push_back({{q.x, q.y}, level, p.a.descriptors.ptr(static_cast<int>(i))});
    source.push_back(static_cast<int>(i));
  }
  std::vector<int> levels;
  for (const cv::KeyPoint& k : p.b.keypoints) levels.push_back(k.octave);
  const KeypointGrid grid(p.b.undistorted, levels, cv::Size(kWidth, kHeight));
  ProjectionSearchOptions options;
  options.radius = 4.0;
  const std::vector<Match> matches = search_by_projection(points, p.b, grid, extractor().scales(), options);
  ASSERT_GT(matches.size(), 150u);
  int correct = 0;
  for (const Match& m : matches) {
    correct += cv::norm(apply(p.H, p.a.keypoints[source[m.query]].pt) - p.b.keypoints[m.train].pt) < kCorrectPx;
  }
  EXPECT_GE(static_cast<double>(correct) / matches.size(), 0.9);
}

TEST(Matching, PredictedLevelFollowsDistance) {
  // Seen at 2 m on level 0: from 1 m it is twice as large -> about log(2)/log(1.2) = 3.8 levels up.
  EXPECT_EQ(predict_level(2.0, 2.0, 0, 1.2, 8), 0);
  EXPECT_EQ(predict_level(1.0, 2.0, 0, 1.2, 8), 4);
  EXPECT_EQ(predict_level(0.1, 2.0, 0, 1.2, 8), 7);  // clamped
  EXPECT_EQ(predict_level(2.4, 2.0, 1, 1.2, 8), 0);
}

// A rectified pair of a textured fronto-parallel plane: the right image is the left one shifted
// by the disparity d = bf / z (bilinear resampling).
void expect_stereo_depth(double depth, double tolerance) {
  constexpr double kBaseline = 0.12;
  const PinholeCamera camera = ideal();
  const double bf = camera.intrinsics().fx * kBaseline;
  const double disparity = bf / depth;
  const cv::Mat left = testing::textured_image(cv::Size(kWidth, kHeight), 31);
  cv::Mat map_x(kHeight, kWidth, CV_32FC1), map_y(kHeight, kWidth, CV_32FC1);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      map_x.at<float>(v, u) = static_cast<float>(u + disparity);  // right(u) = left(u + d)
      map_y.at<float>(v, u) = static_cast<float>(v);
    }
  }
  cv::Mat right;
  cv::remap(left, right, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  const OrbExtractor orb(OrbOptions{}, camera);
  const FeatureSet l = orb.extract(left), r = orb.extract(right);
  const StereoMatcher matcher(StereoMatchOptions{}, bf, orb.scales());
  const DepthMeasurements measured = matcher.match(l, r);
  std::size_t within = 0, total = 0;
  std::vector<double> errors;
  for (std::size_t i = 0; i < l.size(); ++i) {
    if (!measured.has(i) || l.keypoints[i].pt.x > kWidth - disparity - 20) continue;  // shifted in from the border
    ++total;
    errors.push_back(std::abs(measured.depth[i] - depth) / depth);
    within += errors.back() < tolerance;
    EXPECT_NEAR(measured.right_u[i], l.keypoints[i].pt.x - bf / measured.depth[i], 1e-3);
  }
  EXPECT_GT(total, 300u) << "at " << depth << " m";
  // Sub-pixel precision is finest on level 0 and coarsens with the level scale, so a few
  // coarse-level features fall outside: nearly all must be within, and the median well within.
  EXPECT_GE(static_cast<double>(within) / total, 0.95) << "at " << depth << " m";
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], tolerance / 3) << "at " << depth << " m";
}

TEST(Stereo, DepthWithinOnePercentAtTwoMetres) { expect_stereo_depth(2.0, 0.01); }
TEST(Stereo, DepthWithinThreePercentAtFiveMetres) { expect_stereo_depth(5.0, 0.03); }

TEST(Stereo, RejectsBadGeometry) {
  EXPECT_THROW(StereoMatcher(StereoMatchOptions{}, 0.0, {1.0}), Error);
  StereoMatchOptions options;
  options.max_depth = 0.05;
  EXPECT_THROW(StereoMatcher(options, 60.0, {1.0}), Error);
}

TEST(RgbdMeasurements, ReturnExactlyTheDepthImageValue) {
  const cv::Mat image = testing::textured_image(cv::Size(kWidth, kHeight), 41);
  const FeatureSet features = extractor().extract(image);
  cv::Mat depth(kHeight, kWidth, CV_16UC1);
  cv::RNG(3).fill(depth, cv::RNG::UNIFORM, 0, 60000);
  depth(cv::Rect(0, 0, 100, kHeight)).setTo(0);  // missing depth on the left
  CameraOptions camera;
  camera.left = ideal().intrinsics();
  camera.depth_factor = 5000.0;
  camera.depth_near = 0.5;
  camera.depth_far = 10.0;
  camera.virtual_baseline = 0.08;
  const DepthModel model = DepthModel::from_rgbd(camera);
  const DepthMeasurements measured = rgbd_measurements(features, depth, model);
  std::size_t with = 0;
  for (std::size_t i = 0; i < features.size(); ++i) {
    const cv::Point2f& p = features.keypoints[i].pt;
    const double z = depth.at<std::uint16_t>(cvRound(p.y), cvRound(p.x)) / 5000.0;
    if (z < 0.5 || z > 10.0) {
      EXPECT_FALSE(measured.has(i));
      continue;
    }
    ++with;
    EXPECT_FLOAT_EQ(measured.depth[i], static_cast<float>(z));
    EXPECT_FLOAT_EQ(measured.right_u[i], static_cast<float>(features.undistorted[i].x() - model.bf() / z));
  }
  EXPECT_GT(with, 300u);
  EXPECT_EQ(measured.matched(), with);
  EXPECT_THROW(rgbd_measurements(features, cv::Mat(kHeight, kWidth, CV_8UC1), model), Error);
}

}  // namespace
}  // namespace sp
