// Feature front-end benchmarks: ours against cv::ORB with the same parameters, in one run.
// Times come from Google Benchmark; spread and repeatability are reported as counters.
//   build/tests/bench_feature [--benchmark_repetitions=5]
// Needs ../shared/datasets (a TUM frame and a EuRoC pair); exits with a message when absent.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camera/stereo_rig.h"
#include "feature/matcher.h"
#include "feature/orb_extractor.h"
#include "feature/stereo_matcher.h"
#include "system/config.h"

namespace {

namespace fs = std::filesystem;
constexpr int kFeatures = 1000;
constexpr int kLevels = 8;
constexpr float kScale = 1.2f;
constexpr int kSpreadColumns = 16, kSpreadRows = 12;
constexpr double kWarpDegrees = 15.0, kWarpScale = 1.2;
constexpr double kRepeatPixels = 3.0;

fs::path shared() { return fs::path(STILLPOINT_SHARED_DIR) / "datasets"; }

cv::Mat tum_frame() {
  static cv::Mat grey = [] {
    const fs::path folder = shared() / "tum_fr1_rpy_first100" / "rgb";
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder)) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    return cv::imread(files.at(files.size() / 2).string(), cv::IMREAD_GRAYSCALE);
  }();
  return grey;
}

sp::PinholeCamera ideal_camera(cv::Size size, double fx = 517.3) {
  sp::PinholeOptions k;
  k.fx = k.fy = fx;
  k.cx = size.width / 2.0;
  k.cy = size.height / 2.0;
  return sp::PinholeCamera(k, size.width, size.height);
}

sp::OrbOptions orb_options() {
  sp::OrbOptions options;
  options.n_features = kFeatures;
  options.levels = kLevels;
  options.scale_factor = kScale;
  return options;
}

cv::Ptr<cv::ORB> opencv_orb() {
  return cv::ORB::create(kFeatures, kScale, kLevels, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31, 20);
}

double spread(const std::vector<cv::KeyPoint>& keypoints, cv::Size size) {
  std::vector<bool> used(kSpreadColumns * kSpreadRows, false);
  for (const auto& k : keypoints) {
    const int cx = std::min(kSpreadColumns - 1, static_cast<int>(k.pt.x * kSpreadColumns / size.width));
    const int cy = std::min(kSpreadRows - 1, static_cast<int>(k.pt.y * kSpreadRows / size.height));
    used[cy * kSpreadColumns + cx] = true;
  }
  return static_cast<double>(std::count(used.begin(), used.end(), true)) / used.size();
}

// Fraction of keypoints of the first image whose warped position has a keypoint in the second
// within kRepeatPixels (only points that land inside the second image count).
double repeatability(const std::vector<cv::KeyPoint>& a, const std::vector<cv::KeyPoint>& b, const cv::Mat& H,
                     cv::Size size) {
  std::vector<cv::Point2f> pa, warped;
  for (const auto& k : a) pa.push_back(k.pt);
  cv::perspectiveTransform(pa, warped, H);
  int inside = 0, repeated = 0;
  for (const auto& p : warped) {
    if (p.x < 0 || p.y < 0 || p.x >= size.width || p.y >= size.height) continue;
    ++inside;
    for (const auto& k : b) {
      if (std::hypot(k.pt.x - p.x, k.pt.y - p.y) <= kRepeatPixels) {
        ++repeated;
        break;
      }
    }
  }
  return inside ? static_cast<double>(repeated) / inside : 0.0;
}

cv::Mat warp_matrix(cv::Size size) {
  const cv::Mat A =
      cv::getRotationMatrix2D(cv::Point2f(size.width / 2.0f, size.height / 2.0f), kWarpDegrees, kWarpScale);
  cv::Mat H = cv::Mat::eye(3, 3, CV_64F);
  A.copyTo(H(cv::Rect(0, 0, 3, 2)));
  return H;
}

void BM_Extract_Ours(benchmark::State& state) {
  const cv::Mat grey = tum_frame();
  const sp::OrbExtractor extractor(orb_options(), ideal_camera(grey.size()));
  sp::FeatureSet features;
  for (auto _ : state) {
    features = extractor.extract(grey);
    benchmark::DoNotOptimize(features.descriptors.data);
  }
  state.counters["features"] = static_cast<double>(features.size());
  state.counters["spread"] = spread(features.keypoints, grey.size());
}
BENCHMARK(BM_Extract_Ours)->Unit(benchmark::kMillisecond);

void BM_Extract_OpenCV(benchmark::State& state) {
  const cv::Mat grey = tum_frame();
  auto orb = opencv_orb();
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  for (auto _ : state) {
    orb->detectAndCompute(grey, cv::noArray(), keypoints, descriptors);
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(keypoints.size());
  state.counters["spread"] = spread(keypoints, grey.size());
}
BENCHMARK(BM_Extract_OpenCV)->Unit(benchmark::kMillisecond);

// The same two, with OpenCV's thread pool limited to one thread (ours then runs level by level).
template <void (*Benchmark)(benchmark::State&)>
void single_thread(benchmark::State& state) {
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  Benchmark(state);
  cv::setNumThreads(threads);
}
BENCHMARK(single_thread<BM_Extract_Ours>)->Name("BM_Extract_Ours_1thread")->Unit(benchmark::kMillisecond);
BENCHMARK(single_thread<BM_Extract_OpenCV>)->Name("BM_Extract_OpenCV_1thread")->Unit(benchmark::kMillisecond);

void BM_Repeatability(benchmark::State& state) {
  const cv::Mat grey = tum_frame();
  const cv::Mat H = warp_matrix(grey.size());
  cv::Mat warped;
  cv::warpPerspective(grey, warped, H, grey.size());
  const sp::OrbExtractor extractor(orb_options(), ideal_camera(grey.size()));
  auto orb = opencv_orb();
  double ours = 0, theirs = 0;
  for (auto _ : state) {
    ours = repeatability(extractor.extract(grey).keypoints, extractor.extract(warped).keypoints, H, grey.size());
    std::vector<cv::KeyPoint> a, b;
    orb->detect(grey, a);
    orb->detect(warped, b);
    theirs = repeatability(a, b, H, grey.size());
  }
  state.counters["ours"] = ours;
  state.counters["opencv"] = theirs;
}
BENCHMARK(BM_Repeatability)->Unit(benchmark::kMillisecond)->Iterations(1);

struct EurocPair {
  cv::Mat left, right;
  sp::StereoRig rig;
};

const EurocPair& euroc_pair() {
  static const EurocPair pair = [] {
    const fs::path mav0 = shared() / "euroc_V1_01_easy_micro" / "mav0";
    const std::string name = "1403715273262142976.png";
    // The calibration the SLAM runs use: configs/euroc.yaml (masking off: no model needed here).
    const sp::CameraOptions camera =
        sp::load_config(fs::path(STILLPOINT_SOURCE_DIR) / "configs" / "euroc.yaml", {"dynamic.enabled=false"}).camera;
    EurocPair out{{}, {}, sp::StereoRig(camera)};
    out.rig.rectify(cv::imread((mav0 / "cam0" / "data" / name).string(), cv::IMREAD_GRAYSCALE),
                    cv::imread((mav0 / "cam1" / "data" / name).string(), cv::IMREAD_GRAYSCALE), out.left, out.right);
    return out;
  }();
  return pair;
}

void BM_StereoMatch(benchmark::State& state) {
  const EurocPair& pair = euroc_pair();
  sp::OrbOptions options = orb_options();
  const sp::OrbExtractor extractor(options, pair.rig.rectified());
  const sp::FeatureSet left = extractor.extract(pair.left);
  const sp::FeatureSet right = extractor.extract(pair.right);
  const sp::StereoMatcher matcher(sp::StereoMatchOptions{}, pair.rig.bf(), extractor.scales());
  sp::DepthMeasurements measured;
  for (auto _ : state) {
    measured = matcher.match(left, right);
    benchmark::DoNotOptimize(measured.depth.data());
  }
  state.counters["left_features"] = static_cast<double>(left.size());
  state.counters["with_depth"] = static_cast<double>(measured.matched());
}
BENCHMARK(BM_StereoMatch)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  if (!fs::is_directory(shared() / "tum_fr1_rpy_first100") || !fs::is_directory(shared() / "euroc_V1_01_easy_micro")) {
    std::cerr << "bench_feature: needs the real frames in " << shared() << " (TUM fr1/rpy, EuRoC V1_01)\n";
    return 1;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
