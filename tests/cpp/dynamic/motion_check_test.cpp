// The instance motion check on exact synthetic features: a person's points seen by a moving
// camera, standing still, walking, shifting their weight, or starting to walk after standing.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "dynamic/motion_check.h"

namespace sp {
namespace {

constexpr double kFps = 30.0;
constexpr double kBf = 40.0;  // fx x 0.08 m
const cv::Size kSize(640, 480);

PinholeCamera camera() {
  PinholeOptions intrinsics;
  intrinsics.fx = intrinsics.fy = 500.0;
  intrinsics.cx = 320.0;
  intrinsics.cy = 240.0;
  return PinholeCamera(intrinsics, kSize.width, kSize.height);
}

// A flat person 3 m ahead: a grid of points, each with its own random descriptor.
struct Person {
  std::vector<Eigen::Vector3d> points;
  cv::Mat descriptors;
  explicit Person(int count, std::uint32_t seed = 1) : descriptors(count, OrbExtractor::kDescriptorBytes, CV_8UC1) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int i = 0; i < count; ++i) {
      points.emplace_back(-0.25 + 0.5 * (i % 8) / 7.0, -0.6 + 1.2 * (i / 8) / std::max(1, (count - 1) / 8), 3.0);
      for (int b = 0; b < OrbExtractor::kDescriptorBytes; ++b) descriptors.at<unsigned char>(i, b) = byte(rng);
    }
  }
};

// The still background: a wall of points 5 m ahead, each with its own descriptor.
const Person& wall() {
  static const Person points = [] {
    Person p(0, 99);
    std::mt19937 rng(99);
    std::uniform_int_distribution<int> byte(0, 255);
    p.descriptors.create(96, OrbExtractor::kDescriptorBytes, CV_8UC1);
    for (int i = 0; i < 96; ++i) {
      p.points.emplace_back(-3.0 + 6.0 * (i % 12) / 11.0, -2.0 + 4.0 * (i / 12) / 7.0, 5.0);
      for (int b = 0; b < OrbExtractor::kDescriptorBytes; ++b) p.descriptors.at<unsigned char>(i, b) = byte(rng);
    }
    return p;
  }();
  return points;
}

// One frame: the camera at x = 1 cm per frame, the person offset by `shift` (world x), and the
// wall's points outside the person's mask.
struct Frame {
  SE3 T_cw = SE3::Identity();
  FeatureSet features, background;
  DepthMeasurements depth, background_depth;
  cv::Mat mask;
};

// Appends the projections of `points` (rows `rows` of their descriptors) seen from T_cw.
void add_views(const SE3& T_cw, const std::vector<Eigen::Vector3d>& points, const cv::Mat& descriptors,
               const std::vector<int>& rows, FeatureSet& features, DepthMeasurements& depth) {
  const PinholeCamera cam = camera();
  cv::Mat kept;
  for (int i : rows) {
    const Eigen::Vector3d p = T_cw * points[static_cast<std::size_t>(i)];
    const Eigen::Vector2d uv = cam.project_undistorted(p);
    cv::KeyPoint keypoint(cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())), 31.0f);
    keypoint.octave = 0;
    features.keypoints.push_back(keypoint);
    features.undistorted.push_back(uv);
    depth.depth.push_back(static_cast<float>(p.z()));
    depth.right_u.push_back(static_cast<float>(uv.x() - kBf / p.z()));
    kept.push_back(descriptors.row(i));
  }
  if (features.descriptors.empty()) {
    features.descriptors = kept;
  } else if (!kept.empty()) {
    cv::vconcat(features.descriptors, kept, features.descriptors);
  }
}

void add_background(Frame& frame) {
  const PinholeCamera cam = camera();
  std::vector<int> rows;
  for (std::size_t i = 0; i < wall().points.size(); ++i) {
    const Eigen::Vector2d uv = cam.project_undistorted(frame.T_cw * wall().points[i]);
    const cv::Point p(cvRound(uv.x()), cvRound(uv.y()));
    if (p.x < 0 || p.y < 0 || p.x >= kSize.width || p.y >= kSize.height || frame.mask.at<unsigned char>(p)) continue;
    rows.push_back(static_cast<int>(i));
  }
  add_views(frame.T_cw, wall().points, wall().descriptors, rows, frame.background, frame.background_depth);
}

Frame view(const Person& person, int index, double shift) {
  const PinholeCamera cam = camera();
  Frame frame;
  frame.T_cw.translation() = Eigen::Vector3d(-0.01 * index, 0.0, 0.0);
  frame.features.descriptors = person.descriptors.clone();
  frame.mask = cv::Mat::zeros(kSize, CV_8UC1);
  std::vector<cv::Point> pixels;
  for (const Eigen::Vector3d& X : person.points) {
    const Eigen::Vector3d p = frame.T_cw * (X + Eigen::Vector3d(shift, 0.0, 0.0));
    const Eigen::Vector2d uv = cam.project_undistorted(p);
    cv::KeyPoint keypoint(cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())), 31.0f);
    keypoint.octave = 0;
    frame.features.keypoints.push_back(keypoint);
    frame.features.undistorted.push_back(uv);
    frame.depth.depth.push_back(static_cast<float>(p.z()));
    frame.depth.right_u.push_back(static_cast<float>(uv.x() - kBf / p.z()));
    pixels.emplace_back(cvRound(uv.x()), cvRound(uv.y()));
  }
  constexpr int kMargin = 12;  // [px] the mask's dilation
  const cv::Rect box = cv::boundingRect(pixels);
  cv::rectangle(frame.mask, box - cv::Point(kMargin, kMargin) + cv::Size(2 * kMargin, 2 * kMargin), cv::Scalar(255),
                cv::FILLED);
  add_background(frame);
  return frame;
}

std::vector<Instance> labelled(const cv::Mat& mask) {
  Instance instance;
  instance.class_name = "person";
  instance.mask = mask;
  return {instance};
}

struct Step {
  bool usable = false;  // before tracking: the region's features go to tracking
  RegionJudgement judgement;
  std::vector<KeyframeKeypoints> cull;
};

// Runs `frames` frames of the person offset by shift(i); attach_at: attach keypoints 0..2 of a
// keyframe made at that frame, if the region is usable then.
// contradicted_at: tracking reports the region contradicted from that frame on.
std::vector<Step> run(InstanceMotionCheck& check, const Person& person, int frames,
                      const std::function<double(int)>& shift, int attach_at = -1, int contradicted_at = -1) {
  std::vector<Step> steps;
  for (int i = 0; i < frames; ++i) {
    const Frame frame = view(person, i, shift(i));
    check.begin(static_cast<std::size_t>(i), frame.mask, labelled(frame.mask));
    Step step;
    EXPECT_EQ(check.regions().size(), 1u) << "frame " << i;
    step.usable = check.usable(0);
    if (i == attach_at && step.usable) check.attach(0, {0, 7, {0, 1, 2}});
    const CheckOutcome outcome =
        check.finish(frame.T_cw, frame.features, frame.depth, frame.background, frame.background_depth,
                     contradicted_at >= 0 && i >= contradicted_at ? std::vector<int>{0} : std::vector<int>{});
    EXPECT_EQ(outcome.regions.size(), 1u);
    if (!outcome.regions.empty()) step.judgement = outcome.regions[0];
    step.cull = outcome.cull;
    steps.push_back(step);
  }
  return steps;
}

InstanceMotionCheck make_check(const MotionCheckOptions& options = {}) {
  return InstanceMotionCheck(options, camera(), kBf);
}

TEST(MotionCheck, AStandingPersonIsUsedAfterTheConfirmationWindowAndNotBefore) {
  const MotionCheckOptions options;
  InstanceMotionCheck check = make_check(options);
  const std::vector<Step> steps = run(check, Person(40), 60, [](int) { return 0.0; });
  // Static evidence starts once a frame static_baseline_frames back exists; confirm_frames of it
  // make the region static, and the next frame uses it.
  const int first_used = options.static_baseline_frames + options.confirm_frames;
  for (int i = 0; i < 60; ++i) {
    EXPECT_EQ(steps[static_cast<std::size_t>(i)].usable, i >= first_used) << "frame " << i;
  }
  EXPECT_EQ(steps.back().judgement.state, RegionState::Static);
  EXPECT_EQ(steps.back().judgement.label, "person");
  EXPECT_EQ(steps.back().judgement.projected, 40u);
  EXPECT_EQ(steps.back().judgement.found, 40u);
  EXPECT_EQ(steps.back().judgement.found_long, 40u);
}

TEST(MotionCheck, AWalkingPersonIsMovingFromTheFirstEvidenceAndNeverUsed) {
  const MotionCheckOptions options;
  InstanceMotionCheck check = make_check(options);
  const double speed = 0.5;  // [m/s]
  const std::vector<Step> steps = run(check, Person(40), 40, [&](int i) { return speed * i / kFps; });
  for (int i = 0; i < 40; ++i) {
    const Step& step = steps[static_cast<std::size_t>(i)];
    EXPECT_FALSE(step.usable) << "frame " << i;
    const RegionState expected = i < options.baseline_frames ? RegionState::Untested : RegionState::Moving;
    EXPECT_EQ(step.judgement.state, expected) << "frame " << i;
  }
}

// Swaying by 3 cm (a peak speed of 0.063 m/s) stays within the threshold over 5 frames but not
// over a second: with the long baseline the person is never used, without it they are.
TEST(MotionCheck, APersonSwayingByThreeCentimetresIsUsedOnlyWithoutTheLongBaseline) {
  const double amplitude = 0.03, period = 3.0;  // [m], [s]
  const auto sway = [&](int i) { return amplitude * std::sin(2.0 * M_PI * i / kFps / period); };
  const auto used_frames = [&](const MotionCheckOptions& options) {
    InstanceMotionCheck check = make_check(options);
    int used = 0;
    for (const Step& step : run(check, Person(40), 120, sway)) used += step.usable;
    return used;
  };
  MotionCheckOptions long_baseline;
  EXPECT_EQ(used_frames(long_baseline), 0);
  MotionCheckOptions short_only;
  short_only.static_baseline_frames = short_only.baseline_frames;
  EXPECT_GE(used_frames(short_only), 90);
}

TEST(MotionCheck, APersonWhoStartsWalkingIsMaskedAgainAndTheKeypointsMadeFromThemAreCulled) {
  const MotionCheckOptions options;
  InstanceMotionCheck check = make_check(options);
  const int start = 50;  // walks from frame 50 at 0.5 m/s
  const int frames = 65;
  const std::vector<Step> steps = run(
      check, Person(40), frames, [&](int i) { return i < start ? 0.0 : 0.5 * (i - start) / kFps; }, 45);
  ASSERT_TRUE(steps[45].usable);
  // The frame baseline_frames back still sees the person where they stood, so evidence is
  // immediate: moving_frames frames of it and the region is masked again.
  int turned = -1;
  for (int i = start; i < frames; ++i) {
    if (steps[static_cast<std::size_t>(i)].judgement.state == RegionState::Moving) {
      turned = i;
      break;
    }
  }
  ASSERT_GE(turned, start);
  EXPECT_LE(turned, start + options.moving_frames);
  const std::vector<KeyframeKeypoints>& cull = steps[static_cast<std::size_t>(turned)].cull;
  ASSERT_EQ(cull.size(), 1u);
  EXPECT_EQ(cull[0].keyframe, 7);
  EXPECT_EQ(cull[0].keypoints, (std::vector<int>{0, 1, 2}));
  for (int i = turned + 1; i < frames; ++i) {
    EXPECT_FALSE(steps[static_cast<std::size_t>(i)].usable) << "frame " << i;
    EXPECT_TRUE(steps[static_cast<std::size_t>(i)].cull.empty()) << "culled twice at frame " << i;
  }
}

// Tracking found the used region's matches against the background's pose (a person who starts to
// walk pulls the pose along, so projection may still find their points): moving in that very
// frame, without moving_frames of evidence, and the keypoints made from it are culled.
TEST(MotionCheck, AUsedRegionTrackingContradictsIsMaskedAgainAtOnce) {
  MotionCheckOptions options;
  options.moving_frames = 3;
  InstanceMotionCheck check = make_check(options);
  const int contradicted = 50;
  const std::vector<Step> steps = run(
      check, Person(40), 55, [](int) { return 0.0; }, 45, contradicted);
  ASSERT_TRUE(steps[contradicted - 1].usable);
  EXPECT_EQ(steps[contradicted - 1].judgement.state, RegionState::Static);
  const Step& step = steps[contradicted];
  EXPECT_EQ(step.judgement.state, RegionState::Moving);
  ASSERT_EQ(step.cull.size(), 1u);
  EXPECT_EQ(step.cull[0].keyframe, 7);
  EXPECT_EQ(step.cull[0].keypoints, (std::vector<int>{0, 1, 2}));
  for (int i = contradicted + 1; i < 55; ++i) EXPECT_FALSE(steps[static_cast<std::size_t>(i)].usable) << "frame " << i;
}

TEST(MotionCheck, TooFewFeaturesGiveNoEvidenceAndTheRegionStaysMasked) {
  MotionCheckOptions options;
  options.min_points = 10;
  InstanceMotionCheck check = make_check(options);
  const std::vector<Step> steps = run(check, Person(8), 60, [](int) { return 0.0; });
  for (const Step& step : steps) {
    EXPECT_FALSE(step.usable);
    EXPECT_EQ(step.judgement.state, RegionState::Untested);
  }
}

TEST(MotionCheck, UntrackedFramesGiveNoEvidence) {
  InstanceMotionCheck check = make_check();
  const Person person(40);
  for (int i = 0; i < 40; ++i) {
    const Frame frame = view(person, i, 0.0);
    check.begin(static_cast<std::size_t>(i), frame.mask, {});
    const CheckOutcome outcome =
        check.finish(std::nullopt, frame.features, frame.depth, frame.background, frame.background_depth);
    ASSERT_EQ(outcome.regions.size(), 1u);
    EXPECT_EQ(outcome.regions[0].state, RegionState::Untested);
    EXPECT_EQ(outcome.regions[0].projected, 0u);
    EXPECT_TRUE(outcome.regions[0].label.empty());
  }
}

TEST(MotionCheck, RegionsAreTheMasksComponentsAndSmallOnesAreLeftOut) {
  cv::Mat mask = cv::Mat::zeros(kSize, CV_8UC1);
  cv::rectangle(mask, cv::Rect(10, 10, 50, 80), cv::Scalar(255), cv::FILLED);
  cv::rectangle(mask, cv::Rect(200, 100, 40, 40), cv::Scalar(255), cv::FILLED);
  cv::rectangle(mask, cv::Rect(400, 300, 5, 5), cv::Scalar(255), cv::FILLED);
  const MaskRegions regions = mask_regions(mask, 64);
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_EQ(regions.area[0], 50 * 80);
  EXPECT_EQ(regions.box(1), cv::Rect(200, 100, 40, 40));
  EXPECT_EQ(regions.at({30.0f, 40.0f}), 0);
  EXPECT_EQ(regions.at({220.0f, 120.0f}), 1);
  EXPECT_EQ(regions.at({402.0f, 302.0f}), -1);  // too small: not judged
  EXPECT_EQ(regions.at({-5.0f, 0.0f}), -1);
  EXPECT_TRUE(mask_regions(cv::Mat(), 1).labels.empty());
}

// With this frame's own segmentation each instance is a region, touching or not, and the dilation
// ring around each belongs to it.
TEST(MotionCheck, OwnSegmentationsGiveOneRegionPerInstance) {
  Instance a, b;
  a.class_name = "mask 1";
  b.class_name = "mask 2";
  a.mask = cv::Mat::zeros(kSize, CV_8UC1);
  b.mask = cv::Mat::zeros(kSize, CV_8UC1);
  cv::rectangle(a.mask, cv::Rect(100, 100, 60, 120), cv::Scalar(255), cv::FILLED);
  cv::rectangle(b.mask, cv::Rect(160, 100, 60, 120), cv::Scalar(255), cv::FILLED);  // touches a
  const int dilation = 6;
  const cv::Mat mask = cv::Mat(a.mask | b.mask).clone();
  cv::Mat grown;
  cv::dilate(mask, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * dilation + 1, 2 * dilation + 1)));
  ASSERT_EQ(mask_regions(grown, 64).size(), 1u);  // one component
  const MaskRegions regions = instance_regions(grown, {a, b}, dilation, 64);
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_EQ(regions.at({130.f, 160.f}), 0);
  EXPECT_EQ(regions.at({190.f, 160.f}), 1);
  EXPECT_EQ(regions.at({96.f, 160.f}), 0);   // in the dilation ring of a
  EXPECT_EQ(regions.at({224.f, 160.f}), 1);  // and of b
  EXPECT_EQ(regions.at({300.f, 300.f}), -1);
  InstanceMotionCheck check = make_check();
  check.begin(0, grown, {a, b}, true);
  EXPECT_EQ(check.regions().size(), 2u);
  check.begin(1, grown, {a, b}, false);  // a carried mask: its components
  EXPECT_EQ(check.regions().size(), 1u);
}

// Two people touching become one region: it is static only when both were.
TEST(MotionCheck, MergedRegionsTakeTheLeastStaticState) {
  MotionCheckOptions options;
  options.confirm_frames = 2;
  options.baseline_frames = options.static_baseline_frames = 1;
  InstanceMotionCheck check = make_check(options);
  const Person standing(40, 1), walking(40, 2);
  auto frame_of = [&](int i) {  // the walker starts 0.9 m to the right and walks left at 0.5 m/s
    Frame a = view(standing, i, 0.0), b = view(walking, i, 0.9 - 0.5 * i / kFps);
    Frame both = a;
    both.mask = a.mask | b.mask;
    for (std::size_t k = 0; k < b.features.size(); ++k) {
      both.features.keypoints.push_back(b.features.keypoints[k]);
      both.features.undistorted.push_back(b.features.undistorted[k]);
      both.depth.depth.push_back(b.depth.depth[k]);
      both.depth.right_u.push_back(b.depth.right_u[k]);
    }
    cv::vconcat(a.features.descriptors, b.features.descriptors, both.features.descriptors);
    both.background = {};
    both.background_depth = {};
    add_background(both);
    return both;
  };
  int merged = -1;
  for (int i = 0; i < 40 && merged < 0; ++i) {
    const Frame frame = frame_of(i);
    check.begin(static_cast<std::size_t>(i), frame.mask, {});
    if (check.regions().size() == 1) {
      merged = i;
      EXPECT_FALSE(check.usable(0));
      break;
    }
    ASSERT_EQ(check.regions().size(), 2u) << "frame " << i;
    const int standing_region = check.regions().at(frame.features.keypoints[0].pt);
    EXPECT_EQ(check.usable(standing_region), i >= options.baseline_frames + options.confirm_frames) << "frame " << i;
    EXPECT_FALSE(check.usable(1 - standing_region)) << "frame " << i;
    check.finish(frame.T_cw, frame.features, frame.depth, frame.background, frame.background_depth);
  }
  EXPECT_GT(merged, options.baseline_frames + options.confirm_frames);
}

}  // namespace
}  // namespace sp
