#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "dynamic/yolo_masker.h"
#include "support/temp_dir.h"

namespace sp {
namespace {

constexpr int kClasses = 80, kRows = 4 + kClasses + 32;

// Synthetic outputs for a 64x64 input: prototype 0 is +1 on the top-left quarter and -1 elsewhere,
// prototype 1 the same on the bottom-right quarter; a coefficient of 10 picks one.
struct Outputs {
  cv::Mat output0, output1;
};

Outputs synthetic(const std::vector<std::array<float, 7>>& anchors) {  // cx cy w h class score prototype
  const int n = static_cast<int>(anchors.size());
  const int size0[3] = {1, kRows, n};
  Outputs out{cv::Mat(3, size0, CV_32F, cv::Scalar(0)), {}};
  for (int a = 0; a < n; ++a) {
    for (int r = 0; r < 4; ++r) out.output0.ptr<float>()[r * n + a] = anchors[a][r];
    out.output0.ptr<float>()[(4 + static_cast<int>(anchors[a][4])) * n + a] = anchors[a][5];
    out.output0.ptr<float>()[(4 + kClasses + static_cast<int>(anchors[a][6])) * n + a] = 10.0f;
  }
  const int size1[4] = {1, 32, 16, 16};
  out.output1 = cv::Mat(4, size1, CV_32F, cv::Scalar(-1));
  float* protos = out.output1.ptr<float>();
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      if (y < 8 && x < 8) protos[0 * 256 + y * 16 + x] = 1.0f;
      if (y >= 8 && x >= 8) protos[1 * 256 + y * 16 + x] = 1.0f;
    }
  }
  return out;
}

DynamicOptions options_for(std::vector<std::string> classes) {
  DynamicOptions options;
  options.classes = std::move(classes);
  return options;
}

TEST(YoloDecode, KnownBoxesScoresAndMasksWithNmsAndClassFilter) {
  const Outputs out = synthetic({{16, 16, 32, 32, 0, 0.9f, 0},    // a person, top-left
                                 {17, 16, 32, 30, 0, 0.7f, 0},    // its duplicate: suppressed
                                 {48, 48, 32, 32, 56, 0.8f, 1},   // a chair, bottom-right
                                 {40, 20, 10, 10, 0, 0.3f, 0}});  // below the confidence
  const LetterboxGeometry identity{1.0, 0, 0};
  const std::vector<Instance> people =
      decode_yolo_seg(out.output0, out.output1, identity, cv::Size(64, 64), cv::Size(64, 64), options_for({"person"}));
  ASSERT_EQ(people.size(), 1u);
  EXPECT_EQ(people[0].class_name, "person");
  EXPECT_FLOAT_EQ(people[0].score, 0.9f);
  EXPECT_NEAR(people[0].box.x, 0.0, 1e-4);
  EXPECT_NEAR(people[0].box.width, 32.0, 1e-4);
  EXPECT_GE(cv::countNonZero(people[0].mask(cv::Rect(0, 0, 30, 30))), 30 * 30);
  EXPECT_EQ(cv::countNonZero(people[0].mask(cv::Rect(34, 0, 30, 64))), 0);
  const std::vector<Instance> both = decode_yolo_seg(out.output0, out.output1, identity, cv::Size(64, 64),
                                                     cv::Size(64, 64), options_for({"person", "chair"}));
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[1].class_name, "chair");
  EXPECT_EQ(cv::countNonZero(both[1].mask(cv::Rect(0, 0, 30, 30))), 0);
}

TEST(YoloDecode, LetterboxGeometryMapsBackToTheImage) {
  const LetterboxGeometry g = letterbox_geometry(cv::Size(640, 480), cv::Size(640, 640));
  EXPECT_DOUBLE_EQ(g.scale, 1.0);
  EXPECT_EQ(g.pad_x, 0);
  EXPECT_EQ(g.pad_y, 80);
  const cv::Mat boxed = letterbox(cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 20, 30)), cv::Size(640, 640), g);
  EXPECT_EQ(boxed.size(), cv::Size(640, 640));
  EXPECT_EQ(boxed.at<cv::Vec3b>(40, 320), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(boxed.at<cv::Vec3b>(320, 320), cv::Vec3b(10, 20, 30));
  const LetterboxGeometry half = letterbox_geometry(cv::Size(1280, 960), cv::Size(640, 480));
  EXPECT_DOUBLE_EQ(half.scale, 0.5);
  EXPECT_EQ(half.pad_x, 0);
  EXPECT_EQ(half.pad_y, 0);
}

std::filesystem::path model(const char* name) { return testing::shared_dir() / "models" / name; }

TEST(YoloMasker, RejectsFilesThatAreNotYoloSegModels) {
  testing::TempDir dir;
  DynamicOptions options;
  options.model.value = dir.write("broken.onnx", "not an onnx file");
  try {
    YoloSegMasker masker(options);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.onnx: OpenCV cannot load"), std::string::npos) << e.what();
  }
  if (!std::filesystem::is_regular_file(model("selfie_segmentation.onnx"))) {
    GTEST_SKIP() << "../shared/models/selfie_segmentation.onnx not found";
  }
  options.model.value = model("selfie_segmentation.onnx");
  options.input_width = options.input_height = 256;
  EXPECT_THROW(YoloSegMasker{options}, ConfigError);
}

TEST(YoloMasker, FindsThePeopleInARealBonnFrame) {
  const std::filesystem::path frames = testing::shared_dir() / "datasets" / "bonn_crowd_busy100" / "rgb";
  if (!std::filesystem::is_regular_file(model("yolo11n-seg-480x640-dq.onnx")) ||
      !std::filesystem::is_directory(frames)) {
    GTEST_SKIP() << "the shared YOLO11n-seg model or the Bonn frames are not found";
  }
  DynamicOptions options;
  options.enabled = true;
  options.model.value = model("yolo11n-seg-480x640-dq.onnx");
  options.input_height = 480;
  YoloSegMasker masker(options);
  EXPECT_EQ(masker.class_count(), 80);
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(frames)) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  const Segmentation result = masker.segment(cv::imread(files.front().string()));
  // Measured (stillpoint-segment, this model, dilation 0): one person at confidence 0.5, standing at
  // the left edge, box (-0.2, 18.2, 116.4 x 461.5), 25610 pixels = 8.3 % of the image. The others of
  // the 2-3 walkers are cut by the border or hidden in this frame. Bounds: that, +-20 %.
  ASSERT_EQ(result.instances.size(), 1u);
  const Instance& person = result.instances.front();
  EXPECT_EQ(person.class_name, "person");
  EXPECT_GT(person.score, 0.7);
  EXPECT_LT(person.box.x, 5.0);
  EXPECT_NEAR(person.box.width, 116.4, 0.2 * 116.4);
  EXPECT_NEAR(person.box.height, 461.5, 0.2 * 461.5);
  const double area = cv::countNonZero(result.dynamic_mask) / static_cast<double>(result.dynamic_mask.total());
  EXPECT_NEAR(area, 0.0834, 0.2 * 0.0834);
}

}  // namespace
}  // namespace sp
