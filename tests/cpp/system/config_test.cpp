#include <gtest/gtest.h>

#include "core/error.h"
#include "support/fixture_datasets.h"
#include "system/config.h"
#include "system/dataset_check.h"
#include "system/run_geometry.h"

namespace sp {
namespace {

using namespace sp::testing;
namespace fs = std::filesystem;

TEST(Config, EveryShippedConfigLoadsAndPrintsBackTheSame) {
  // Every config masks with the shared model; without ../shared the rest is still checked.
  const bool models = fs::is_regular_file(shared_dir() / "models" / "yolo11n-seg-320-dq.onnx");
  const std::vector<std::string> overrides =
      models ? std::vector<std::string>{} : std::vector<std::string>{"dynamic.enabled=false"};
  std::size_t count = 0;
  for (const auto& entry : fs::directory_iterator(source_dir() / "configs")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const SlamConfig config = load_config(entry.path(), overrides);
    EXPECT_TRUE(config.dynamic.enabled || !models) << "masking must be on by default in every camera config";
    TempDir dir;
    const SlamConfig again = load_config(dir.write("printed.yaml", config_to_yaml(config)));
    EXPECT_EQ(config_to_yaml(again), config_to_yaml(config));
    ++count;
  }
  EXPECT_GE(count, 10u);
}

TEST(Config, ShippedCalibrationsHaveTheDocumentedValues) {
  const std::vector<std::string> unmasked{"dynamic.enabled=false"};  // calibration only
  const SlamConfig bonn = load_config(source_dir() / "configs" / "bonn.yaml", unmasked);
  EXPECT_DOUBLE_EQ(bonn.camera.left.fx, 542.822841);
  EXPECT_DOUBLE_EQ(bonn.camera.depth_factor, 5000.0);
  const SlamConfig sim = load_config(source_dir() / "configs" / "sim_stereo.yaml", unmasked);
  EXPECT_EQ(sim.camera.width, 540);
  EXPECT_DOUBLE_EQ(sim.camera.left.fx, 477.225);
  EXPECT_DOUBLE_EQ(sim.camera.baseline, 0.07);
  const SlamConfig euroc = load_config(source_dir() / "configs" / "euroc.yaml", unmasked);
  ASSERT_TRUE(euroc.camera.right.has_value());
  EXPECT_FALSE(euroc.camera.rectified);
  EXPECT_EQ(euroc.camera.right_from_left.size(), 16u);
}

const std::string kFixtureCamera = R"(camera:
  type: rgbd
  width: 64
  height: 48
  fx: 50
  fy: 50
  cx: 32
  cy: 24
)";
// Masking is on by default and needs a model; these fixtures run unmasked.
const std::string kFixtureRgbd = kFixtureCamera + "dynamic:\n  enabled: false\n";

TEST(Config, AnOrbSlamSettingsFileIsNamedWithTheCommandThatConvertsIt) {
  TempDir dir;
  const fs::path settings = dir.write("TUM1.yaml", "%YAML:1.0\nCamera.fx: 517.306408\nCamera.bf: 40.0\n");
  try {
    load_config(settings);
    FAIL() << "an ORB-SLAM settings file is not a config";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("stillpoint config import " + settings.string()), std::string::npos)
        << e.what();
  }
}

TEST(DatasetCheck, SummarisesAFixtureAndRejectsAMismatchedSensor) {
  TempDir dir;
  write_tum_fixture(dir / "tum", 6);
  write_stillpoint_fixture(dir / "stereo", 3);
  const SlamConfig config = load_config(dir.write("c.yaml", kFixtureRgbd));
  const DatasetSummary summary = check_dataset(config, dir / "tum", DatasetCheckOptions{});
  EXPECT_EQ(summary.frames, 6u);
  EXPECT_EQ(summary.frames_checked, 6u);
  EXPECT_TRUE(summary.has_groundtruth);
  const std::string text = format_summary(summary);
  EXPECT_NE(text.find("frames:       6"), std::string::npos) << text;
  EXPECT_NE(text.find("ground truth: yes"), std::string::npos) << text;
  try {
    check_dataset(config, dir / "stereo", DatasetCheckOptions{});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("is a stereo dataset"), std::string::npos) << e.what();
  }
}

TEST(DatasetCheck, MonocularDatasetsAreCheckedButASlamRunRefusesThem) {
  TempDir dir;
  write_monocular_fixture(dir / "mono", 3);
  std::string text = kFixtureRgbd;
  text.replace(text.find("type: rgbd"), 10, "type: monocular");
  const SlamConfig config = load_config(dir.write("c.yaml", text));
  const DatasetSummary summary = check_dataset(config, dir / "mono", DatasetCheckOptions{});
  EXPECT_EQ(summary.frames_checked, 3u);
  EXPECT_NE(format_summary(summary).find("monocular (one camera; a SLAM run refuses it"), std::string::npos);
  try {
    make_run_geometry(config);
    FAIL() << "a monocular camera has no depth for SLAM";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("camera.type is 'monocular'"), std::string::npos) << e.what();
  }
  const SlamConfig rgbd = load_config(dir.write("rgbd.yaml", kFixtureRgbd));
  EXPECT_THROW(check_dataset(rgbd, dir / "mono", DatasetCheckOptions{}), ConfigError);
}

TEST(RunGeometry, RgbdCloseDepthIsTheSensorRangeUnlessSetAndNeverBeyondIt) {
  TempDir dir;
  const fs::path file = dir.write("rgbd.yaml", kFixtureRgbd);
  const SlamConfig config = load_config(file);
  EXPECT_DOUBLE_EQ(make_run_geometry(config).close_depth, config.camera.depth_far);
  EXPECT_DOUBLE_EQ(make_run_geometry(load_config(file, {"tracking.rgbd_close_depth=1.5"})).close_depth, 1.5);
  const SlamConfig beyond = load_config(file, {"tracking.rgbd_close_depth=1000"});
  EXPECT_DOUBLE_EQ(make_run_geometry(beyond).close_depth, beyond.camera.depth_far);
  EXPECT_THROW(load_config(file, {"tracking.rgbd_close_depth=-1"}), ConfigError);
}

TEST(DatasetCheck, WrongResolutionInConfigIsCaughtOnTheFirstFrame) {
  TempDir dir;
  write_tum_fixture(dir / "tum", 2);
  SlamConfig config = load_config(dir.write("c.yaml", kFixtureRgbd));
  config.camera.width = 640;
  EXPECT_THROW(check_dataset(config, dir / "tum", DatasetCheckOptions{}), DatasetError);
  config.dataset.on_bad_frame = BadFramePolicy::Skip;
  const DatasetSummary summary = check_dataset(config, dir / "tum", DatasetCheckOptions{});
  EXPECT_EQ(summary.frames_bad, 2u);
  EXPECT_EQ(summary.frames_checked, 0u);
}

TEST(Config, DynamicSectionValidatesClassesAndModelPath) {
  TempDir dir;
  const auto file = dir.write("d.yaml", kFixtureCamera + R"(dynamic:
  enabled: true
  model: missing.onnx
  classes: [person, chiar]
  input_width: 500
)");
  try {
    load_config(file);
    FAIL();
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("dynamic.classes[1] = 'chiar': expected a COCO class name (did you mean 'chair'?)"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("dynamic.model"), std::string::npos) << message;
    EXPECT_NE(message.find("dynamic.input_width = '500': expected a multiple of 32"), std::string::npos) << message;
  }
}

TEST(Config, LoopSectionIsCheckedLikeEveryOther) {
  TempDir dir;
  const auto file = dir.write("l.yaml", kFixtureCamera + R"(loop:
  enabled: true
  min_word_matches: 10
  min_ransac_inliers: 12
  global_ba_iterations: 0
  max_drift_ratio: -1
  confirmaton: 2
)");
  try {
    load_config(file);
    FAIL();
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("loop.min_ransac_inliers = '12': expected at most loop.min_word_matches (10)"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("loop.global_ba_iterations"), std::string::npos) << message;
    EXPECT_NE(message.find("loop.max_drift_ratio"), std::string::npos) << message;
    EXPECT_NE(message.find("confirmations"), std::string::npos) << message;  // did you mean
  }
  const SlamConfig off =
      load_config(dir.write("off.yaml", kFixtureCamera + "dynamic:\n  enabled: false\nloop:\n  enabled: false\n"));
  EXPECT_FALSE(off.loop.enabled);
}

}  // namespace
}  // namespace sp
