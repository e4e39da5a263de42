#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"
#include "feature/orb_extractor.h"
#include "support/images.h"

namespace sp {
namespace {

constexpr int kWidth = 640, kHeight = 480;

PinholeCamera camera(double k1 = 0.0) {
  PinholeOptions k;
  k.fx = k.fy = 500.0;
  k.cx = kWidth / 2.0;
  k.cy = kHeight / 2.0;
  k.k1 = k1;
  return PinholeCamera(k, kWidth, kHeight);
}

OrbExtractor extractor(int features = 1000) {
  OrbOptions options;
  options.n_features = features;
  return OrbExtractor(options, camera());
}

// Bright squares (slightly blurred, as a lens would) on a dark background: every square's corner
// pixel has a keypoint within one pixel along each axis (FAST's maximum lies on the corner pixel
// or its inner diagonal neighbour).
TEST(OrbExtractor, FindsKnownCornersWithinOnePixel) {
  cv::Mat image(kHeight, kWidth, CV_8UC1, cv::Scalar(30));
  std::vector<cv::Point2f> corners;
  constexpr int kSide = 44;
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 6; ++col) {
      const cv::Point top_left(50 + col * 95 + row * 3, 50 + row * 100 + col * 2);
      cv::rectangle(image, top_left, top_left + cv::Point(kSide, kSide), cv::Scalar(220), cv::FILLED);
      for (const cv::Point offset :
           {cv::Point(0, 0), cv::Point(kSide, 0), cv::Point(0, kSide), cv::Point(kSide, kSide)}) {
        corners.emplace_back(top_left + offset);
      }
    }
  }
  cv::GaussianBlur(image, image, cv::Size(5, 5), 1.0);
  const FeatureSet features = extractor().extract(image);
  int found = 0;
  for (const cv::Point2f& corner : corners) {
    bool near = false;
    for (const cv::KeyPoint& k : features.keypoints) {
      near = near || (std::abs(k.pt.x - corner.x) <= 1.0f && std::abs(k.pt.y - corner.y) <= 1.0f);
    }
    found += near;
  }
  EXPECT_EQ(found, static_cast<int>(corners.size()));
}

// A wedge drawn analytically at angle theta (no resampling): its intensity-centroid orientation
// follows theta to within 3 degrees, all the way round.
TEST(OrbExtractor, OrientationOfARotatedPatchWithinThreeDegrees) {
  const OrbExtractor orb = extractor();
  const cv::Point centre(100, 100);
  constexpr double kHalfAngle = 40.0, kRadius = 14.0;
  constexpr int kSubpixelBits = 8;  // cv::fillConvexPoly's fixed-point vertices
  for (double theta = 0.0; theta < 360.0; theta += 7.5) {
    cv::Mat image(200, 200, CV_8UC1, cv::Scalar(40));
    std::vector<cv::Point> wedge{{centre.x << kSubpixelBits, centre.y << kSubpixelBits}};
    for (double a = theta - kHalfAngle; a <= theta + kHalfAngle + 1e-9; a += 2.0) {
      const double r = a * CV_PI / 180.0;
      wedge.emplace_back(cvRound((centre.x + kRadius * std::cos(r)) * (1 << kSubpixelBits)),
                         cvRound((centre.y + kRadius * std::sin(r)) * (1 << kSubpixelBits)));
    }
    cv::fillConvexPoly(image, wedge, cv::Scalar(230), cv::LINE_AA, kSubpixelBits);
    double difference = std::fmod(orb.orientation(image, centre) - theta + 720.0, 360.0);
    if (difference > 180.0) difference -= 360.0;
    EXPECT_LT(std::abs(difference), 3.0) << "theta " << theta;
  }
}

TEST(OrbExtractor, DescriptorsSurviveInPlaneRotation) {
  const cv::Mat image = testing::textured_image(cv::Size(kWidth, kHeight), 3);
  const cv::Point2f centre(kWidth / 2.0f, kHeight / 2.0f);
  const cv::Mat R = cv::getRotationMatrix2D(centre, 30.0, 1.0);
  cv::Mat rotated;
  cv::warpAffine(image, rotated, R, image.size());
  const OrbExtractor orb = extractor();
  const FeatureSet a = orb.extract(image), b = orb.extract(rotated);
  std::vector<int> same, unrelated;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a.keypoints[i].octave != 0 || cv::norm(a.keypoints[i].pt - centre) > 200) continue;
    const cv::Point2f& p = a.keypoints[i].pt;
    const cv::Point2f q(static_cast<float>(R.at<double>(0, 0) * p.x + R.at<double>(0, 1) * p.y + R.at<double>(0, 2)),
                        static_cast<float>(R.at<double>(1, 0) * p.x + R.at<double>(1, 1) * p.y + R.at<double>(1, 2)));
    for (std::size_t j = 0; j < b.size(); ++j) {
      if (b.keypoints[j].octave == 0 && cv::norm(b.keypoints[j].pt - q) < 1.5) {
        same.push_back(
            descriptor_distance(a.descriptors.ptr(static_cast<int>(i)), b.descriptors.ptr(static_cast<int>(j))));
        unrelated.push_back(descriptor_distance(a.descriptors.ptr(static_cast<int>(i)),
                                                b.descriptors.ptr(static_cast<int>((j + 97) % b.size()))));
        break;
      }
    }
  }
  ASSERT_GT(same.size(), 40u);
  std::nth_element(same.begin(), same.begin() + same.size() / 2, same.end());
  std::nth_element(unrelated.begin(), unrelated.begin() + unrelated.size() / 2, unrelated.end());
  EXPECT_LT(same[same.size() / 2], 30);            // measured 15 of 256 bits
  EXPECT_GT(unrelated[unrelated.size() / 2], 80);  // measured 96
}

cv::Mat random_mask(std::mt19937& rng) {
  cv::Mat mask(kHeight, kWidth, CV_8UC1, cv::Scalar(0));
  std::uniform_int_distribution<int> x(0, kWidth - 1), y(0, kHeight - 1), r(2, 80), n(1, 12);
  for (int i = n(rng); i > 0; --i) {
    if (i % 2) {
      cv::circle(mask, cv::Point(x(rng), y(rng)), r(rng), cv::Scalar(255), cv::FILLED);
    } else {
      cv::rectangle(mask, cv::Rect(x(rng), y(rng), r(rng) * 2, r(rng)), cv::Scalar(255), cv::FILLED);
    }
  }
  return mask;
}

// Property: whatever the mask, no keypoint's centre lies on an excluded pixel, at any level.
TEST(OrbExtractor, NoKeypointInsideARandomMask) {
  const cv::Mat image = testing::textured_image(cv::Size(kWidth, kHeight), 8);
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 60; ++trial) {
    const cv::Mat mask = random_mask(rng);
    const int dilation = trial % 3 == 0 ? 7 : 0;  // masks arrive dilated by the masker (dynamic.dilation_px)
    const cv::Mat grown = ExclusionMask(mask).dilated(dilation).pixels();
    const FeatureSet features = extractor(1000).extract(image, ExclusionMask(grown));
    EXPECT_GT(features.masked_out, 0u);
    EXPECT_GT(features.size(), 500u);
    for (const cv::KeyPoint& k : features.keypoints) {
      ASSERT_EQ(grown.at<unsigned char>(cvRound(k.pt.y), cvRound(k.pt.x)), 0)
          << "trial " << trial << ": keypoint at " << k.pt << " (level " << k.octave << ") is masked";
    }
  }
}

// Both sides in one pass: the outside is exactly what extract() gives, the inside lies on the mask,
// its count follows the share asked for, and no mask means no inside.
TEST(OrbExtractor, BothSidesOfAMaskInOnePass) {
  const cv::Mat image = testing::textured_image(cv::Size(kWidth, kHeight), 8);
  std::mt19937 rng(7);
  const OrbExtractor orb = extractor(1000);
  for (int trial = 0; trial < 10; ++trial) {
    const ExclusionMask mask(random_mask(rng));
    const FeatureSet alone = orb.extract(image, mask);
    const auto [outside, inside] = orb.extract_both(image, mask, 0.3);
    ASSERT_EQ(outside.size(), alone.size());
    EXPECT_EQ(cv::norm(outside.descriptors, alone.descriptors, cv::NORM_HAMMING), 0.0);
    for (std::size_t i = 0; i < alone.size(); ++i) ASSERT_EQ(outside.keypoints[i].pt, alone.keypoints[i].pt);
    EXPECT_GT(inside.size(), 100u);
    EXPECT_LE(inside.size(), 300u + orb.quotas().size());  // 30 % of the quota (rounded per level)
    ASSERT_EQ(inside.descriptors.rows, static_cast<int>(inside.size()));
    for (const cv::KeyPoint& k : inside.keypoints) {
      ASSERT_TRUE(mask.excluded(cvRound(k.pt.x), cvRound(k.pt.y))) << "trial " << trial << ": " << k.pt;
    }
  }
  EXPECT_TRUE(orb.extract_both(image, ExclusionMask(), 0.3).second.keypoints.empty());
}

TEST(OrbExtractor, QuotasSpreadAndDeterminism) {
  const cv::Mat image = testing::textured_image(cv::Size(kWidth, kHeight), 4);
  const OrbExtractor orb = extractor();
  int total = 0;
  for (int quota : orb.quotas()) total += quota;
  EXPECT_EQ(total, 1000);
  EXPECT_GT(orb.quotas().front(), orb.quotas().back());
  const FeatureSet features = orb.extract(image);
  EXPECT_EQ(features.size(), 1000u);
  EXPECT_EQ(features.descriptors.rows, 1000);
  EXPECT_EQ(features.pyramid.size(), 8u);
  std::vector<int> per_level(8, 0);
  for (const cv::KeyPoint& k : features.keypoints) {
    ++per_level[static_cast<std::size_t>(k.octave)];
    EXPECT_FLOAT_EQ(k.size, static_cast<float>(31 * orb.scales()[static_cast<std::size_t>(k.octave)]));
    EXPECT_GE(k.pt.x, 0.0f);
    EXPECT_LT(k.pt.x, kWidth);
  }
  EXPECT_GT(per_level[0], per_level[7]);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const FeatureSet single = orb.extract(image);
  cv::setNumThreads(threads);
  ASSERT_EQ(single.size(), features.size());
  EXPECT_EQ(cv::norm(single.descriptors, features.descriptors, cv::NORM_INF), 0.0);
  for (std::size_t i = 0; i < single.size(); ++i) EXPECT_EQ(single.keypoints[i].pt, features.keypoints[i].pt);
}

TEST(OrbExtractor, WeakTextureFallsBackToTheLowerThreshold) {
  // Contrast 12 grey levels: FAST at 20 finds nothing, at 7 it does.
  cv::Mat image(kHeight, kWidth, CV_8UC1, cv::Scalar(100));
  for (int y = 20; y < kHeight - 40; y += 40) {
    for (int x = 20; x < kWidth - 40; x += 40)
      cv::rectangle(image, cv::Rect(x, y, 18, 18), cv::Scalar(112), cv::FILLED);
  }
  OrbOptions strict;
  strict.min_fast = strict.ini_fast = 20;
  EXPECT_EQ(OrbExtractor(strict, camera()).extract(image).size(), 0u);
  EXPECT_GT(extractor().extract(image).size(), 100u);
}

TEST(OrbExtractor, UndistortedCoordinatesAndBadInput) {
  const cv::Mat image = testing::textured_image(cv::Size(kWidth, kHeight), 9);
  OrbOptions options;
  const PinholeCamera distorted = camera(-0.25);
  const FeatureSet features = OrbExtractor(options, distorted).extract(image);
  ASSERT_EQ(features.undistorted.size(), features.size());
  for (std::size_t i = 0; i < features.size(); i += 50) {
    const Eigen::Vector2d expected =
        distorted.undistort_point({features.keypoints[i].pt.x, features.keypoints[i].pt.y});
    EXPECT_LT((features.undistorted[i] - expected).norm(), 1e-9);
  }
  const OrbExtractor orb = extractor();
  cv::Mat colour;
  cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  EXPECT_THROW(orb.extract(colour), Error);
  EXPECT_THROW(orb.extract(image, ExclusionMask(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)))), Error);
  options.levels = 40;
  EXPECT_THROW(OrbExtractor(options, camera()), ConfigError);
}

}  // namespace
}  // namespace sp
