// Pose optimisation as tracking runs it (4 rounds of at most 10 iterations, Huber, outliers out
// between rounds): the dense solver (optim/pose_optimizer.h) against the Ceres solve it replaced
// (tests/cpp/support/ceres_pose_reference.h), on the same problem.
//   build/tests/bench_optim [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
// The problem: 450 observations (a tracked frame's local-map matches), 3 in 4 with depth, 1 px
// noise, 10 % outliers, starting 0.5 deg and 1 cm off.
// Local BA (optim/bundle_adjustment.h) at the size the 3000-frame route's last lap gives it
// (run.json keyframes[].ba): 10 keyframes optimised, 20 fixed, 1600 points, each seen by 5 of the
// 30, 3 in 4 with depth, 1 px noise, 5 % outliers, the optimised poses 0.3 deg and 1 cm off and
// the points 2 cm: our window solver (optim/schur_ba.h) against Ceres's (BaOptions::dense_max_poses
// 0), on the same problem.
#include <benchmark/benchmark.h>

#include <random>

#include "optim/bundle_adjustment.h"
#include "optim/pose_optimizer.h"
#include "support/ceres_pose_reference.h"

namespace {

constexpr int kObservations = 450;
constexpr double kOutlierShare = 0.1;
constexpr double kDepthShare = 0.75;
const sp::ProjectionModel kModel{525.0, 525.0, 319.5, 239.5, 525.0 * 0.08};

struct Problem {
  sp::SE3 start;
  std::vector<sp::PoseObservation> observations;
};

Problem tracking_problem() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> xy(-1.5, 1.5), z(1.0, 6.0), uniform(0.0, 1.0), pixel(0.0, 640.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  const sp::SE3 truth =
      sp::se3_from_translation_quaternion({0.3, -0.2, 0.5}, Eigen::Quaterniond(0.96, 0.12, -0.2, 0.15));
  Problem problem;
  for (int i = 0; i < kObservations; ++i) {
    const Eigen::Vector3d p_c(xy(rng), xy(rng), z(rng));
    double predicted[3];
    sp::project(kModel, p_c, 3, predicted, nullptr);
    sp::Measurement m{{predicted[0] + noise(rng), predicted[1] + noise(rng)}, -1.0, 1.0};
    if (uniform(rng) < kDepthShare) m.right_u = predicted[2] + noise(rng);
    if (uniform(rng) < kOutlierShare) m.uv = {pixel(rng), 0.75 * pixel(rng)};
    problem.observations.push_back({truth.inverse() * p_c, m});
  }
  constexpr double kStartRotation = 0.5 * 3.14159265358979323846 / 180.0;  // [rad]
  constexpr double kStartTranslation = 0.01;                               // [m]
  problem.start =
      sp::se3_exp((Eigen::Matrix<double, 6, 1>() << kStartRotation, 0.0, 0.0, kStartTranslation, 0.0, 0.0).finished()) *
      truth;
  return problem;
}

void BM_PoseDense(benchmark::State& state) {
  const Problem problem = tracking_problem();
  for (auto _ : state) benchmark::DoNotOptimize(sp::optimize_pose(problem.start, problem.observations, kModel));
}
BENCHMARK(BM_PoseDense)->Unit(benchmark::kMicrosecond);

void BM_PoseCeres(benchmark::State& state) {
  const Problem problem = tracking_problem();
  for (auto _ : state) {
    benchmark::DoNotOptimize(sp::reference::optimize_pose_with_ceres(problem.start, problem.observations, kModel));
  }
}
BENCHMARK(BM_PoseCeres)->Unit(benchmark::kMicrosecond);

struct BaInput {
  std::vector<sp::BaPose> poses;
  std::vector<Eigen::Vector3d> points;
  std::vector<sp::BaObservation> observations;
};

// optimised: the poses solved (10: local BA; more: a global BA's size), with twice as many fixed
// and 160 points per optimised pose.
BaInput local_ba_problem(int optimised) {
  constexpr int kObserversPerPoint = 5, kPointsPerPose = 160;
  const int keyframes = 3 * optimised, points = kPointsPerPose * optimised;
  constexpr double kSpacing = 0.1;                                        // [m] between keyframes
  constexpr double kPoseRotation = 0.3 * 3.14159265358979323846 / 180.0;  // [rad]
  constexpr double kPoseTranslation = 0.01, kPointOffset = 0.02;          // [m]
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> xy(-2.0, 2.0), z(2.0, 6.0), uniform(0.0, 1.0), pixel(0.0, 640.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_int_distribution<int> first_observer(0, keyframes - kObserversPerPoint);
  BaInput input;
  std::vector<sp::SE3> truth;
  for (int k = 0; k < keyframes; ++k) {
    truth.push_back(sp::se3_from_translation_quaternion({-kSpacing * k, 0.0, 0.0}, Eigen::Quaterniond::Identity()));
    sp::SE3 start = truth.back();
    if (k < optimised) {
      const Eigen::Matrix<double, 6, 1> off =
          (Eigen::Matrix<double, 6, 1>() << kPoseRotation * noise(rng), kPoseRotation * noise(rng),
           kPoseRotation * noise(rng), kPoseTranslation * noise(rng), kPoseTranslation * noise(rng),
           kPoseTranslation * noise(rng))
              .finished();
      start = sp::se3_exp(off) * start;
    }
    input.poses.push_back({start, k >= optimised});
  }
  for (int n = 0; n < points; ++n) {
    // every other point is seen first by an optimised keyframe, the rest anywhere; each lies
    // in front of the middle of its observers
    const int first = n % 2 == 0 ? n / 2 % optimised : first_observer(rng);
    const Eigen::Vector3d X(xy(rng) + kSpacing * (first + kObserversPerPoint / 2.0), xy(rng), z(rng));
    input.points.push_back(X + kPointOffset * Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    for (int k = first; k < first + kObserversPerPoint; ++k) {
      double predicted[3];
      sp::project(kModel, truth[static_cast<std::size_t>(k)] * X, 3, predicted, nullptr);
      sp::Measurement m{{predicted[0] + noise(rng), predicted[1] + noise(rng)}, -1.0, 1.0};
      if (uniform(rng) < kDepthShare) m.right_u = predicted[2] + noise(rng);
      if (uniform(rng) < kOutlierShare / 2.0) m.uv = {pixel(rng), 0.75 * pixel(rng)};
      input.observations.push_back({static_cast<std::size_t>(k), static_cast<std::size_t>(n), m});
    }
  }
  return input;
}

void local_ba(benchmark::State& state, sp::BaOptions options) {
  const BaInput input = local_ba_problem(static_cast<int>(state.range(0)));
  options.dense_max_poses = options.dense_max_poses == 0 ? 0 : static_cast<int>(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(sp::bundle_adjust(input.poses, input.points, input.observations, kModel, options));
  }
}

void BM_LocalBaWindow(benchmark::State& state) { local_ba(state, sp::BaOptions{}); }
BENCHMARK(BM_LocalBaWindow)->ArgName("optimised")->Arg(10)->Arg(64)->Arg(150)->Arg(300)->Unit(benchmark::kMillisecond);

void BM_LocalBaCeres(benchmark::State& state) {
  sp::BaOptions options;
  options.dense_max_poses = 0;
  local_ba(state, options);
}
BENCHMARK(BM_LocalBaCeres)->ArgName("optimised")->Arg(10)->Arg(64)->Arg(150)->Arg(300)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
