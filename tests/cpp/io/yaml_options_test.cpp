#include <gtest/gtest.h>

#include "camera/camera_options.h"
#include "core/error.h"
#include "io/dataset_options.h"
#include "io/yaml_options.h"
#include "support/temp_dir.h"

namespace sp {
namespace {

using sp::testing::TempDir;

struct Sample {
  DatasetOptions dataset;
  CameraOptions camera;
  ConfigPath model;
  std::vector<std::string> names{"a"};

  template <class V>
  void visit(V& v) {
    v.section("dataset", dataset, "dataset");
    v.section("camera", camera, "camera");
    v("model", model, Spec("a path"));
    v("names", names, Spec("names"));
  }
  void check(Issues&, const std::string&) const {}
};

const char* kGood = R"(
camera:
  type: stereo
  width: 752
  height: 480
  fx: 458.654
  fy: 457.296
  cx: 367.215
  cy: 248.375
  baseline: 0.11
model: models/net.onnx
names: [x, y]
)";

TEST(YamlOptionsReader, ReadsValuesAndResolvesPathsAgainstTheFile) {
  TempDir dir;
  const auto file = dir.write("sub/run.yaml", kGood);
  const Sample s = read_options_file<Sample>(file);
  EXPECT_EQ(s.camera.type, SensorType::Stereo);
  EXPECT_EQ(s.camera.width, 752);
  EXPECT_DOUBLE_EQ(s.camera.left.fx, 458.654);
  EXPECT_DOUBLE_EQ(s.camera.baseline, 0.11);
  EXPECT_FALSE(s.camera.right.has_value());
  EXPECT_EQ(s.model.value, dir.path() / "sub" / "models" / "net.onnx");
  EXPECT_EQ(s.names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(s.dataset.on_bad_frame, BadFramePolicy::Stop);  // default kept
}

// One load reports an unknown key, a wrong type and a bad enum together, with lines.
TEST(YamlOptionsReader, CollectsAllProblemsAtOnce) {
  TempDir dir;
  const auto file = dir.write("bad.yaml", R"(camera:
  type: rgdb
  width: 640
  height: abc
  fx: 500
  fy: 500
  cx: 320
  cy: 240
  depth_factr: 5000
)");
  try {
    read_options_file<Sample>(file);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file.string() + ": 3 problems"), std::string::npos) << message;
    EXPECT_NE(message.find("line 2: camera.type = 'rgdb': expected one of: rgbd, stereo"), std::string::npos)
        << message;
    EXPECT_NE(message.find("line 4: camera.height = 'abc': expected an integer"), std::string::npos) << message;
    EXPECT_NE(message.find("line 9: camera.depth_factr: unknown key (did you mean 'depth_factor'?)"), std::string::npos)
        << message;
  }
}

TEST(YamlOptionsReader, ReportsMissingRequiredKeysRangesAndCrossFieldChecks) {
  TempDir dir;
  const auto file = dir.write("bad.yaml", R"(camera:
  type: stereo
  width: -3
  fx: 500
  fy: 500
  cx: 320
  rectified: true
dataset:
  association_max_dt: 5
)");
  try {
    read_options_file<Sample>(file);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("camera.width = '-3': expected a number > 0"), std::string::npos) << message;
    EXPECT_NE(message.find("camera.height: missing"), std::string::npos) << message;
    EXPECT_NE(message.find("camera.cy: missing"), std::string::npos) << message;
    EXPECT_NE(message.find("camera.baseline"), std::string::npos) << message;  // stereo needs one
    EXPECT_NE(message.find("dataset.association_max_dt = '5'"), std::string::npos) << message;
  }
}

TEST(YamlOptionsReader, RejectsSyntaxErrorsAndMissingFilesWithTheirName) {
  TempDir dir;
  const auto file = dir.write("broken.yaml", "camera: [1, 2\n");
  try {
    read_options_file<Sample>(file);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.yaml:"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not valid YAML"), std::string::npos);
  }
  EXPECT_THROW(read_options_file<Sample>(dir / "nope.yaml"), ConfigError);
  const auto list = dir.write("list.yaml", "- 1\n- 2\n");
  EXPECT_THROW(read_options_file<Sample>(list), ConfigError);
}

TEST(YamlOptionsWriter, PrintedConfigReadsBackToTheSameValues) {
  TempDir dir;
  Sample original = read_options_file<Sample>(dir.write("a.yaml", kGood));
  original.camera.right = PinholeOptions{};
  original.camera.right->fx = 1.0 / 3.0;
  original.camera.right->fy = 2.0;
  original.camera.right_from_left = {1, 0, 0, -0.1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const std::string text = options_to_yaml(original);
  EXPECT_NE(text.find("  fx: 458.654  # focal length along x [px]"), std::string::npos) << text;
  const Sample again = read_options_file<Sample>(dir.write("b.yaml", text));
  EXPECT_EQ(options_to_yaml(again), text);
  EXPECT_EQ(again.camera.right->fx, 1.0 / 3.0);  // shortest round-trip formatting, bit exact
  EXPECT_EQ(again.model.value, original.model.value);
}

TEST(YamlOptionsReader, OverridesSetValuesAndTheirProblemsNameTheOverride) {
  TempDir dir;
  const auto file = dir.write("run.yaml", kGood);
  const Sample s = read_options_file<Sample>(file, {"camera.width=640", "names=[p, q, r]", "dataset.layout=tum"});
  EXPECT_EQ(s.camera.width, 640);
  EXPECT_EQ(s.names.size(), 3u);
  EXPECT_EQ(s.dataset.layout, DatasetLayout::Tum);
  try {
    read_options_file<Sample>(file, {"camera.fx=abc", "extra.key=1"});
    FAIL();
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("(--set camera.fx=abc) camera.fx = 'abc': expected a finite number"), std::string::npos)
        << message;
    EXPECT_NE(message.find("(--set extra.key=1) extra: unknown key"), std::string::npos) << message;
  }
  EXPECT_THROW(read_options_file<Sample>(file, {"camera.fx.deeper=1"}), ConfigError);
  EXPECT_THROW(read_options_file<Sample>(file, {"no_equals_sign"}), ConfigError);
}

// A dataset folder that is a symbolic link: `..` in its camera.yaml means the parent of the
// folder the link points to, as when the operating system opens the path.
TEST(YamlOptionsReader, PathsInASymlinkedFolderAreRelativeToWhereTheFolderReallyIs) {
  TempDir dir;
  std::string config = kGood;
  const std::string model = "models/net.onnx";
  config.replace(config.find(model), model.size(), "../" + model);
  dir.write("store/seq/run.yaml", config);
  dir.write("store/models/net.onnx", "weights");
  std::filesystem::create_directories(dir / "work");
  std::filesystem::create_directory_symlink(dir / "store" / "seq", dir / "work" / "seq");
  const Sample s = read_options_file<Sample>(dir / "work" / "seq" / "run.yaml");
  EXPECT_EQ(s.model.value, std::filesystem::canonical(dir / "store" / "models" / "net.onnx"));
  EXPECT_TRUE(std::filesystem::is_regular_file(s.model.value));
}

// A path in the file is relative to the file; one given with --set is relative to the working
// directory (`--config SEQ/camera.yaml --set dynamic.mask_folder=SEQ/mask` means ./SEQ/mask).
TEST(YamlOptionsReader, OverriddenPathsAreRelativeToTheWorkingDirectory) {
  TempDir dir;
  const auto file = dir.write("seq/run.yaml", kGood);
  EXPECT_EQ(read_options_file<Sample>(file).model.value, dir.path() / "seq" / "models" / "net.onnx");
  const Sample overridden = read_options_file<Sample>(file, {"model=seq/other.onnx"});
  EXPECT_EQ(overridden.model.value, (std::filesystem::current_path() / "seq" / "other.onnx").lexically_normal());
  EXPECT_EQ(read_options_file<Sample>(file, {"model=/abs/net.onnx"}).model.value, "/abs/net.onnx");
}

}  // namespace
}  // namespace sp
