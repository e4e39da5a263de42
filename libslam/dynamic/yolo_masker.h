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
// expected ranks, 4 + nc + 32 rows with nc = 80 (COCO), prototypes at a quarter of the input
// size. A detection-only model (YOLOv8/11 detect: one output [1, 4 + 80, N]) is accepted too; its
// instances' masks are their boxes.
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <string>
#include <vector>

#include "dynamic/dynamic_options.h"
#include "dynamic/mask_source.h"

namespace sp {

struct LetterboxGeometry {
  double scale = 1.0;
  int pad_x = 0, pad_y = 0;
};

LetterboxGeometry letterbox_geometry(cv::Size image, cv::Size input);
cv::Mat letterbox(const cv::Mat& image, cv::Size input, const LetterboxGeometry& geometry);

// Decoding of raw outputs (exposed for tests with synthetic tensors). An empty `output1` means a
// detection-only model (output0 [1, 4 + nc, N]): each instance's mask is its box.
std::vector<Instance> decode_yolo_seg(const cv::Mat& output0, const cv::Mat& output1, const LetterboxGeometry& geometry,
                                      cv::Size image, cv::Size input, const DynamicOptions& options);

class YoloSegMasker final : public MaskSourceBase {
 public:
  // Throws ConfigError naming the file and what was expected when the model does not fit.
  explicit YoloSegMasker(const DynamicOptions& options);
  Segmentation segment(const cv::Mat& image_bgr);
  // The network's raw outputs for an image (letterboxed as segment() does), by output name; for
  // comparing this OpenCV's results with another runtime's (`stillpoint model check`).
  std::vector<std::pair<std::string, cv::Mat>> raw_outputs(const cv::Mat& image_bgr);
  Segmentation segment(const FrameImage& frame) override { return segment(frame.image); }
  int class_count() const { return class_count_; }
  bool has_masks() const { return !prototype_output_.empty(); }

 private:
  DynamicOptions options_;
  cv::dnn::Net net_;
  cv::Size input_;
  std::vector<cv::Mat> forward(const cv::Mat& colour, const LetterboxGeometry& geometry);
  int class_count_ = 0;
  std::string box_output_;        // output0
  std::string prototype_output_;  // output1; empty for a detection-only model
};

}  // namespace sp
