#pragma once
// YOLO-seg instance segmentation through OpenCV DNN (Ultralytics ONNX layout; see
// ../shared/models/PROVENANCE.md for files that Debian 12's OpenCV 4.6 runs correctly).
//
// Input: the image letterboxed into the network's input (aspect kept, grey 114 padding, centred),
// RGB, scaled by 1/255. Outputs: output0 [1, 4 + nc + 32, N] (cx, cy, w, h in input pixels; nc
// class scores, already sigmoided; 32 mask coefficients) and output1 [1, 32, H/4, W/4] prototypes.
// Decoding: confidence filter, class-wise NMS, mask = sigmoid(coefficients . prototypes) cropped
// to the box, resized to the input, the letterbox removed, resized to the image, thresholded.
// The model is checked when it is loaded (one forward pass on a blank input): two outputs of the
// expected ranks, 4 + nc + 32 rows with nc >= 1, prototypes at a quarter of the input size.
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <string>
#include <vector>

#include "dynamic/dynamic_options.h"
#include "dynamic/mask_source.h"

namespace sp {

struct Instance {
  int class_id = -1;
  std::string class_name;
  float score = 0.0f;
  cv::Rect2f box;  // image pixels
  cv::Mat mask;    // CV_8UC1, 255 inside, image size
};

struct Segmentation {
  std::vector<Instance> instances;
  cv::Mat dynamic_mask;  // union of the dynamic classes' masks (CV_8UC1, 255 = dynamic)
  double milliseconds = 0.0;
};

struct LetterboxGeometry {
  double scale = 1.0;
  int pad_x = 0, pad_y = 0;
};

LetterboxGeometry letterbox_geometry(cv::Size image, cv::Size input);
cv::Mat letterbox(const cv::Mat& image, cv::Size input, const LetterboxGeometry& geometry);

// Decoding of raw outputs (exposed for tests with synthetic tensors).
std::vector<Instance> decode_yolo_seg(const cv::Mat& output0, const cv::Mat& output1, const LetterboxGeometry& geometry,
                                      cv::Size image, cv::Size input, const DynamicOptions& options);

class YoloSegMasker final : public MaskSourceBase {
 public:
  // Throws ConfigError naming the file and what was expected when the model does not fit.
  explicit YoloSegMasker(const DynamicOptions& options);
  Segmentation segment(const cv::Mat& image_bgr);
  ExclusionMask mask_for(const std::filesystem::path& image_path, const cv::Mat& image) override;
  int class_count() const { return class_count_; }

 private:
  DynamicOptions options_;
  cv::dnn::Net net_;
  cv::Size input_;
  int class_count_ = 0;
  std::vector<int> dynamic_ids_;
};

}  // namespace sp
