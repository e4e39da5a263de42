// Schedulers, mask propagation, the masker facade, and "no keypoint inside the mask" end to end.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "dynamic/dynamic_masker.h"
#include "feature/exclusion_mask.h"
#include "feature/orb_extractor.h"
#include "support/images.h"

namespace sp {
namespace {

const cv::Size kSize(640, 480);

// Test fixture source: the mask of frame i is a 40x40 square at x = 20 + 5 i; records the frames
// it was asked for. Optionally each call waits until the test opens the gate once.
class SquareSource final : public MaskSourceBase {
 public:
  explicit SquareSource(bool gated = false) : gated_(gated) {}
  Segmentation segment(const FrameImage& frame) override {
    if (gated_) {
      std::unique_lock lock(mutex_);
      ++entered_;
      entered_changed_.notify_all();
      opened_.wait(lock, [&] { return permits_ > 0; });
      --permits_;
    }
    {
      std::lock_guard lock(mutex_);
      asked_.push_back(frame.index);
    }
    if (throws_at_ == static_cast<long>(frame.index)) throw DatasetError("fixture: no mask for this frame");
    Segmentation s;
    s.dynamic_mask = square(frame.index);
    Instance instance;
    instance.mask = s.dynamic_mask;
    s.instances.push_back(instance);
    return s;
  }
  static cv::Mat square(std::size_t frame) {
    cv::Mat mask = cv::Mat::zeros(kSize, CV_8UC1);
    mask(cv::Rect(20 + 5 * static_cast<int>(frame), 100, 40, 40)).setTo(255);
    return mask;
  }
  void open() {
    {
      std::lock_guard lock(mutex_);
      ++permits_;
    }
    opened_.notify_all();
  }
  // Waits until `count` calls have reached the gate.
  void wait_entered(int count) {
    std::unique_lock lock(mutex_);
    entered_changed_.wait(lock, [&] { return entered_ >= count; });
  }
  std::vector<std::size_t> asked() {
    std::lock_guard lock(mutex_);
    return asked_;
  }
  long throws_at_ = -1;

 private:
  bool gated_;
  std::mutex mutex_;
  std::condition_variable opened_, entered_changed_;
  int permits_ = 0;
  int entered_ = 0;
  std::vector<std::size_t> asked_;
};

FrameImage frame_at(std::size_t i) { return FrameImage{i, "frame.png", cv::Mat(kSize, CV_8UC1, cv::Scalar(100)), {}}; }

TEST(LaggedScheduler, LagZeroGivesEveryFrameItsOwnSegmentation) {
  SquareSource source;
  LaggedScheduler scheduler(source, 0);
  for (std::size_t i = 0; i < 5; ++i) {
    scheduler.offer(frame_at(i));
    const auto s = scheduler.take();
    ASSERT_TRUE(s);
    EXPECT_EQ(s->frame, i);
  }
}

TEST(LaggedScheduler, LaggedResultsArriveLateAndTheWorkerStartsOnTheNewestFrame) {
  SquareSource source;
  LaggedScheduler scheduler(source, 3);
  std::vector<std::pair<std::size_t, std::size_t>> arrivals;  // (at frame, of frame)
  for (std::size_t i = 0; i < 11; ++i) {
    scheduler.offer(frame_at(i));
    if (const auto s = scheduler.take()) arrivals.emplace_back(i, s->frame);
  }
  // Frame 0 at once (start-up), then a worker busy for 3 frames: 1 -> 4, 4 -> 7, 7 -> 10.
  const std::vector<std::pair<std::size_t, std::size_t>> expected{{0, 0}, {4, 1}, {7, 4}, {10, 7}};
  EXPECT_EQ(arrivals, expected);
  EXPECT_EQ(source.asked(), (std::vector<std::size_t>{0, 1, 4, 7, 10}));
}

TEST(LaggedScheduler, AKeptFrameIsSegmentedBeforeNewerOnes) {
  SquareSource source;
  LaggedScheduler scheduler(source, 3);
  scheduler.offer(frame_at(0));  // start-up
  scheduler.offer(frame_at(1));  // worker busy with 1 until frame 4
  scheduler.offer(frame_at(2));  // waiting
  scheduler.keep(2);             // a keyframe: not replaced by 3
  scheduler.offer(frame_at(3));
  scheduler.offer(frame_at(4));  // 1 released; the worker starts on the kept 2
  EXPECT_EQ(source.asked(), (std::vector<std::size_t>{0, 1, 2}));
}

TEST(LaggedScheduler, TheIntervalSpacesTheStartsAndAKeptFrameStartsAtOnce) {
  SquareSource source;
  LaggedScheduler scheduler(source, 0, 3);  // free at once, a start at most every 3 frames
  std::vector<std::size_t> arrived;
  for (std::size_t i = 0; i < 9; ++i) {
    scheduler.offer(frame_at(i));
    if (i == 5) scheduler.keep(5);  // a keyframe waiting: started at the next offer
    if (const auto s = scheduler.take()) arrived.push_back(s->frame);
  }
  // 0 (start-up), 1 (the first run), 4, the kept 5 (started at frame 6), then 8 (3 after 5).
  EXPECT_EQ(source.asked(), (std::vector<std::size_t>{0, 1, 4, 5, 8}));
  EXPECT_EQ(arrived, (std::vector<std::size_t>{0, 1, 4, 5, 8}));
}

TEST(LaggedScheduler, AnIntervalShorterThanTheLagChangesNothing) {
  SquareSource lagged, spaced;
  LaggedScheduler plain(lagged, 3), with_interval(spaced, 3, 3);
  for (std::size_t i = 0; i < 12; ++i) {
    plain.offer(frame_at(i));
    with_interval.offer(frame_at(i));
  }
  EXPECT_EQ(lagged.asked(), spaced.asked());
}

TEST(ThreadedScheduler, TheWorkerWaitsForTheIntervalUnlessAFrameIsKept) {
  SquareSource source;
  ThreadedScheduler scheduler(source, 5);
  scheduler.offer(frame_at(0));
  ASSERT_TRUE(scheduler.take());  // start-up: frame 0
  scheduler.offer(frame_at(1));   // the first run starts at once
  while (source.asked().size() < 2) std::this_thread::yield();
  scheduler.offer(frame_at(3));  // too soon (1 + 5 = 6): waits
  scheduler.keep(3);             // a keyframe: starts now
  while (source.asked().size() < 3) std::this_thread::yield();
  scheduler.offer(frame_at(4));  // too soon after 3
  scheduler.offer(frame_at(7));  // replaces 4; still too soon (3 + 5 = 8)
  scheduler.offer(frame_at(8));  // starts
  while (source.asked().size() < 4) std::this_thread::yield();
  EXPECT_EQ(source.asked(), (std::vector<std::size_t>{0, 1, 3, 8}));
}

TEST(ThreadedScheduler, FirstFrameIsWaitedForThenOnlyTheNewestWaitingFrameIsSegmented) {
  SquareSource source(true);
  ThreadedScheduler scheduler(source);
  scheduler.offer(frame_at(0));
  source.open();
  const auto first = scheduler.take();  // waits for frame 0
  ASSERT_TRUE(first);
  EXPECT_EQ(first->frame, 0u);
  scheduler.offer(frame_at(1));  // the worker picks 1 and waits at the gate
  source.wait_entered(2);
  EXPECT_FALSE(scheduler.take());  // nothing finished: take() does not wait
  scheduler.offer(frame_at(2));
  scheduler.offer(frame_at(3));  // replaces 2
  source.open();                 // 1 finishes, the worker takes 3
  source.open();                 // 3 finishes
  std::optional<FrameSegmentation> last;
  while (source.asked().size() < 3 || !last || last->frame != 3) {
    if (auto s = scheduler.take()) last = std::move(s);
    std::this_thread::yield();
  }
  EXPECT_EQ(source.asked(), (std::vector<std::size_t>{0, 1, 3}));
}

TEST(ThreadedScheduler, ASourceErrorReachesTheCaller) {
  SquareSource source;
  source.throws_at_ = 0;
  ThreadedScheduler scheduler(source);
  scheduler.offer(frame_at(0));
  EXPECT_THROW(scheduler.take(), DatasetError);
}

// A textured scene: the background shifts by `camera` px per frame, a textured 120x160 "person"
// by `walk` px per frame on top of it. Returns the grey image and the person's true mask.
std::pair<cv::Mat, cv::Mat> scene(int frame, int camera, int walk) {
  static const cv::Mat background = testing::textured_image(cv::Size(kSize.width + 400, kSize.height), 3);
  static const cv::Mat person = testing::textured_image(cv::Size(120, 160), 11);
  cv::Mat image = background(cv::Rect(200 + camera * frame, 0, kSize.width, kSize.height)).clone();
  const cv::Rect at(300 + walk * frame, 160, 120, 160);
  person.copyTo(image(at));
  cv::Mat mask = cv::Mat::zeros(kSize, CV_8UC1);
  mask(at).setTo(255);
  return {image, mask};
}

double iou(const cv::Mat& a, const cv::Mat& b) {
  return static_cast<double>(cv::countNonZero(a & b)) / std::max(1, cv::countNonZero(a | b));
}
double recall(const cv::Mat& truth, const cv::Mat& mask) {
  return static_cast<double>(cv::countNonZero(truth & mask)) / std::max(1, cv::countNonZero(truth));
}

// Carries frame 0's mask to frame `frames` and returns (IoU, recall) with the true mask there.
std::pair<double, double> carried(MaskPropagation mode, int frames, int camera, int walk,
                                  PropagationOptions options = {}) {
  MaskPropagator propagator(mode, options);
  const auto [grey0, mask0] = scene(0, camera, walk);
  Segmentation s;
  s.dynamic_mask = mask0;
  propagator.advance(0, grey0);
  propagator.reset(FrameSegmentation{0, s, grey0});
  PropagatedMask out;
  for (int f = 1; f <= frames; ++f) out = propagator.advance(static_cast<std::size_t>(f), scene(f, camera, walk).first);
  const cv::Mat truth = scene(frames, camera, walk).second;
  EXPECT_EQ(out.source_frame, 0u);
  const cv::Mat mask = out.grown ? out.mask : dilate_disc(out.mask, out.margin_px);
  return {iou(truth, mask), recall(truth, mask)};
}

TEST(MaskPropagator, DenseAndSparseFollowAPersonWalkingAgainstTheCameraMotion) {
  PropagationOptions tight;
  tight.dense_margin_per_frame = 1.0;
  const auto [dense_iou, dense_recall] = carried(MaskPropagation::Dense, 8, 6, -12, tight);
  const auto [sparse_iou, sparse_recall] = carried(MaskPropagation::Sparse, 8, 6, -12);
  const auto [none_iou, none_recall] = carried(MaskPropagation::None, 8, 6, -12);
  EXPECT_GT(dense_recall, 0.95);
  // Dense flow keeps part of the background the walker uncovers (the backward flow there has no
  // true answer and follows the person): conservative, so a lower IoU than the sparse fit.
  EXPECT_GT(dense_iou, 0.6);
  EXPECT_GT(sparse_recall, 0.95);
  EXPECT_GT(sparse_iou, 0.7);
  EXPECT_LT(none_iou, 0.2);  // 8 frames x 12 px: the stale mask has mostly left the person
}

TEST(MaskPropagator, TheMarginGrowsWithTheMasksAge) {
  MaskPropagator propagator(MaskPropagation::Dense);
  const auto [grey0, mask0] = scene(0, 0, 0);
  Segmentation s;
  s.dynamic_mask = mask0;
  propagator.advance(0, grey0);
  propagator.reset(FrameSegmentation{0, s, grey0});
  EXPECT_EQ(propagator.advance(1, grey0).margin_px, 2);
  EXPECT_EQ(propagator.advance(2, grey0).margin_px, 4);
  const PropagatedMask same = propagator.advance(3, grey0);
  EXPECT_GE(recall(mask0, same.mask), 0.99);  // a still scene keeps the mask where it is
}

TEST(DilateDisc, EqualsTheEuclideanDiscAroundEachPixel) {
  cv::Mat mask = cv::Mat::zeros(41, 41, CV_8UC1);
  mask.at<unsigned char>(20, 20) = 255;
  const cv::Mat grown = dilate_disc(mask, 7);
  for (int y = 0; y < 41; ++y) {
    for (int x = 0; x < 41; ++x) {
      const bool inside = (x - 20) * (x - 20) + (y - 20) * (y - 20) <= 49;
      ASSERT_EQ(grown.at<unsigned char>(y, x) != 0, inside) << x << "," << y;
    }
  }
}

TEST(DynamicMasker, AsyncMasksComeFromOlderFramesAndSyncFromTheirOwn) {
  DynamicOptions options;
  options.enabled = true;
  options.policy = MaskPolicy::Async;
  options.sequential_lag_frames = 2;
  DynamicMasker masker(options, false, std::make_unique<SquareSource>());
  std::vector<long> sources;
  for (std::size_t i = 0; i < 6; ++i) sources.push_back(masker.mask_for(frame_at(i), frame_at(i).image).source_frame);
  EXPECT_EQ(sources, (std::vector<long>{0, 0, 0, 1, 1, 3}));
  options.policy = MaskPolicy::Sync;
  options.dilation_px = 3;
  DynamicMasker sync(options, true, std::make_unique<SquareSource>());
  const FrameMask m = sync.mask_for(frame_at(4), frame_at(4).image);
  EXPECT_EQ(m.source_frame, 4);
  EXPECT_EQ(cv::countNonZero(m.mask.pixels()), cv::countNonZero(dilate_disc(SquareSource::square(4), 3)));
}

TEST(DynamicMasker, NoKeypointFallsInsideTheDilatedMask) {
  DynamicOptions options;
  options.enabled = true;
  options.dilation_px = 4;
  DynamicMasker masker(options, false, std::make_unique<SquareSource>());
  const cv::Mat grey = testing::textured_image(kSize, 5);
  const FrameMask m = masker.mask_for(FrameImage{6, "f.png", grey, {}}, grey);
  OrbOptions orb;
  orb.n_features = 500;
  const OrbExtractor extractor(orb, PinholeCamera(PinholeOptions{300, 300, 160, 120}, kSize.width, kSize.height));
  const FeatureSet unmasked = extractor.extract(grey);
  const FeatureSet features = extractor.extract(grey, m.mask);
  const cv::Mat grown = dilate_disc(SquareSource::square(6), 4);
  std::size_t inside_before = 0;
  for (const cv::KeyPoint& k : unmasked.keypoints) inside_before += grown.at<unsigned char>(k.pt) ? 1 : 0;
  ASSERT_GT(inside_before, 5u);  // the test means something: features would be there
  for (const cv::KeyPoint& k : features.keypoints) {
    EXPECT_EQ(grown.at<unsigned char>(cv::Point(cvRound(k.pt.x), cvRound(k.pt.y))), 0) << k.pt;
  }
  EXPECT_GT(features.masked_out, 0u);
}

}  // namespace
}  // namespace sp
