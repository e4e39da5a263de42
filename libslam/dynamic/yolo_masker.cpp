#include "dynamic/yolo_masker.h"

#include <chrono>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "dynamic/coco_classes.h"

namespace sp {

namespace {
constexpr int kMaskCoefficients = 32;
constexpr int kBoxRows = 4;
constexpr int kPrototypeStride = 4;  // prototypes at a quarter of the input resolution
constexpr double kLetterboxGrey = 114.0;
// sigmoid(coefficients . prototypes), zero outside the box, brought from the input to the image.
cv::Mat instance_mask(const std::vector<float>& coefficients, const cv::Mat& output1, const cv::Rect2d& box,
                      const cv::Rect& content, cv::Size image, cv::Size input, double threshold) {
  const int proto_h = output1.size[2], proto_w = output1.size[3];
  const cv::Mat prototypes(kMaskCoefficients, proto_h * proto_w, CV_32F, const_cast<float*>(output1.ptr<float>()));
  const cv::Mat product = cv::Mat(1, kMaskCoefficients, CV_32F, const_cast<float*>(coefficients.data())) * prototypes;
  cv::Mat probability;
  cv::exp(-product.reshape(1, proto_h), probability);
  probability = 1.0 / (1.0 + probability);
  const double sx = static_cast<double>(proto_w) / input.width, sy = static_cast<double>(proto_h) / input.height;
  const cv::Rect proto_box =
      cv::Rect(cv::Point(static_cast<int>(std::floor(box.x * sx)), static_cast<int>(std::floor(box.y * sy))),
               cv::Point(static_cast<int>(std::ceil((box.x + box.width) * sx)),
                         static_cast<int>(std::ceil((box.y + box.height) * sy)))) &
      cv::Rect(0, 0, proto_w, proto_h);
  cv::Mat crop = cv::Mat::zeros(probability.size(), CV_32F);
  if (proto_box.area() > 0) probability(proto_box).copyTo(crop(proto_box));
  cv::Mat full, unboxed, mask;
  cv::resize(crop, full, input, 0, 0, cv::INTER_LINEAR);
  cv::resize(full(content & cv::Rect(0, 0, input.width, input.height)), unboxed, image, 0, 0, cv::INTER_LINEAR);
  cv::compare(unboxed, threshold, mask, cv::CMP_GT);
  return mask;
}

// A detection-only model's mask: the box, clipped to the image.
cv::Mat box_mask(const cv::Rect2f& box, cv::Size image) {
  cv::Mat mask = cv::Mat::zeros(image, CV_8UC1);
  const cv::Rect pixels = cv::Rect(cv::Point(static_cast<int>(std::floor(box.x)), static_cast<int>(std::floor(box.y))),
                                   cv::Point(static_cast<int>(std::ceil(box.x + box.width)),
                                             static_cast<int>(std::ceil(box.y + box.height)))) &
                          cv::Rect(0, 0, image.width, image.height);
  mask(pixels).setTo(255);
  return mask;
}

}  // namespace

LetterboxGeometry letterbox_geometry(cv::Size image, cv::Size input) {
  LetterboxGeometry g;
  g.scale = std::min(static_cast<double>(input.width) / image.width, static_cast<double>(input.height) / image.height);
  const int width = static_cast<int>(std::lround(image.width * g.scale));
  const int height = static_cast<int>(std::lround(image.height * g.scale));
  g.pad_x = (input.width - width) / 2;
  g.pad_y = (input.height - height) / 2;
  return g;
}

cv::Mat letterbox(const cv::Mat& image, cv::Size input, const LetterboxGeometry& g) {
  cv::Mat resized;
  const cv::Size size(static_cast<int>(std::lround(image.cols * g.scale)),
                      static_cast<int>(std::lround(image.rows * g.scale)));
  cv::resize(image, resized, size, 0, 0, cv::INTER_LINEAR);
  cv::Mat out;
  cv::copyMakeBorder(resized, out, g.pad_y, input.height - size.height - g.pad_y, g.pad_x,
                     input.width - size.width - g.pad_x, cv::BORDER_CONSTANT, cv::Scalar::all(kLetterboxGrey));
  return out;
}

std::vector<Instance> decode_yolo_seg(const cv::Mat& output0, const cv::Mat& output1, const LetterboxGeometry& g,
                                      cv::Size image, cv::Size input, const DynamicOptions& options) {
  const int rows = output0.size[1], anchors = output0.size[2];
  const bool has_masks = !output1.empty();
  const int classes = rows - kBoxRows - (has_masks ? kMaskCoefficients : 0);
  const cv::Mat predictions(rows, anchors, CV_32F, const_cast<float*>(output0.ptr<float>()));
  std::vector<bool> wanted(static_cast<std::size_t>(classes), false);
  for (const std::string& name : options.classes) {
    const auto id = coco_class_id(name);
    if (id && *id < classes) wanted[static_cast<std::size_t>(*id)] = true;
  }
  std::map<int, std::vector<int>> by_class;
  std::vector<cv::Rect2d> boxes(static_cast<std::size_t>(anchors));
  std::vector<float> scores(static_cast<std::size_t>(anchors), 0.0f);
  for (int a = 0; a < anchors; ++a) {
    int best = 0;
    float best_score = predictions.at<float>(kBoxRows, a);
    for (int c = 1; c < classes; ++c) {
      const float score = predictions.at<float>(kBoxRows + c, a);
      if (score > best_score) {
        best_score = score;
        best = c;
      }
    }
    if (best_score < options.confidence || !wanted[static_cast<std::size_t>(best)]) continue;
    const float cx = predictions.at<float>(0, a), cy = predictions.at<float>(1, a);
    const float w = predictions.at<float>(2, a), h = predictions.at<float>(3, a);
    boxes[static_cast<std::size_t>(a)] = cv::Rect2d(cx - w / 2, cy - h / 2, w, h);
    scores[static_cast<std::size_t>(a)] = best_score;
    by_class[best].push_back(a);
  }
  const cv::Rect content(g.pad_x, g.pad_y, static_cast<int>(std::lround(image.width * g.scale)),
                         static_cast<int>(std::lround(image.height * g.scale)));
  std::vector<Instance> instances;
  for (const auto& [class_id, members] : by_class) {
    std::vector<cv::Rect2d> class_boxes;
    std::vector<float> class_scores;
    for (int a : members) {
      class_boxes.push_back(boxes[static_cast<std::size_t>(a)]);
      class_scores.push_back(scores[static_cast<std::size_t>(a)]);
    }
    std::vector<int> kept;
    cv::dnn::NMSBoxes(class_boxes, class_scores, static_cast<float>(options.confidence),
                      static_cast<float>(options.nms_iou), kept);
    for (int k : kept) {
      const int a = members[static_cast<std::size_t>(k)];
      const cv::Rect2d& box = boxes[static_cast<std::size_t>(a)];
      Instance instance;
      instance.class_id = class_id;
      instance.class_name = coco_class_names()[static_cast<std::size_t>(class_id)];
      instance.score = scores[static_cast<std::size_t>(a)];
      instance.box =
          cv::Rect2f(static_cast<float>((box.x - g.pad_x) / g.scale), static_cast<float>((box.y - g.pad_y) / g.scale),
                     static_cast<float>(box.width / g.scale), static_cast<float>(box.height / g.scale));
      if (has_masks) {
        std::vector<float> coefficients(kMaskCoefficients);
        for (int c = 0; c < kMaskCoefficients; ++c) {
          coefficients[static_cast<std::size_t>(c)] = predictions.at<float>(kBoxRows + classes + c, a);
        }
        instance.mask = instance_mask(coefficients, output1, box, content, image, input, options.mask_threshold);
      } else {
        instance.mask = box_mask(instance.box, image);
      }
      instances.push_back(std::move(instance));
    }
  }
  std::sort(instances.begin(), instances.end(), [](const Instance& a, const Instance& b) { return a.score > b.score; });
  return instances;
}

YoloSegMasker::YoloSegMasker(const DynamicOptions& options)
    : options_(options), input_(options.input_width, options.input_height) {
  const std::string file = options.model.value.string();
  try {
    net_ = cv::dnn::readNetFromONNX(file);
  } catch (const cv::Exception& e) {
    throw ConfigError("dynamic.model: " + file + ": OpenCV cannot load this ONNX model (" + e.msg + ")");
  }
  const std::string size = std::to_string(input_.width) + "x" + std::to_string(input_.height);
  const std::vector<std::string> names = net_.getUnconnectedOutLayersNames();
  if (names.empty() || names.size() > 2) {
    throw ConfigError("dynamic.model: " + file + ": has " + std::to_string(names.size()) +
                      " outputs; expected YOLO-seg (output0 boxes/scores/coefficients, output1 prototypes) or "
                      "YOLO detect (one output)");
  }
  const cv::Mat blank(input_, CV_8UC3, cv::Scalar::all(kLetterboxGrey));
  std::vector<cv::Mat> outputs;
  try {
    net_.setInput(cv::dnn::blobFromImage(blank, 1.0 / 255.0, input_, cv::Scalar(), true, false));
    net_.forward(outputs, names);
  } catch (const cv::Exception& e) {
    throw ConfigError("dynamic.model: " + file + ": a forward pass at " + size +
                      " failed; expected a YOLO model for that input size (dynamic.input_width/height) (" + e.msg +
                      ")");
  }
  // The prototypes are the 4-D output; boxes, scores and coefficients the 3-D one.
  std::size_t boxes = 0;
  if (outputs.size() == 2 && outputs[0].dims == 4) boxes = 1;
  const cv::Mat& out0 = outputs[boxes];
  box_output_ = names[boxes];
  const int mask_rows = outputs.size() == 2 ? kMaskCoefficients : 0;
  const std::string expected = outputs.size() == 2 ? "output0 [1, 4 + 80 + 32, N] and output1 [1, 32, " +
                                                         std::to_string(input_.height / kPrototypeStride) + ", " +
                                                         std::to_string(input_.width / kPrototypeStride) + "]"
                                                   : "one output [1, 4 + 80, N] (YOLO detect)";
  if (out0.dims != 3 || out0.size[0] != 1 || out0.size[1] <= kBoxRows + mask_rows) {
    throw ConfigError("dynamic.model: " + file + ": outputs do not have the YOLO layout; expected " + expected);
  }
  if (outputs.size() == 2) {
    const cv::Mat& out1 = outputs[1 - boxes];
    prototype_output_ = names[1 - boxes];
    if (out1.dims != 4 || out1.size[0] != 1 || out1.size[1] != kMaskCoefficients ||
        out1.size[2] * kPrototypeStride != input_.height || out1.size[3] * kPrototypeStride != input_.width) {
      throw ConfigError("dynamic.model: " + file + ": outputs do not have the YOLO-seg layout; expected " + expected);
    }
  }
  const std::string shape0 = "[1, " + std::to_string(out0.size[1]) + ", " + std::to_string(out0.size[2]) + "]";
  // [1, N, 85] (YOLOX, YOLOv5: box, objectness, 80 scores per anchor) or [1, N, 4 + 80 (+ 32)].
  const int last = out0.size[2], coco = static_cast<int>(kCocoClassCount);
  const bool anchors_first = out0.size[1] - kBoxRows - mask_rows != coco &&
                             (last == kBoxRows + 1 + coco || last == kBoxRows + coco + mask_rows);
  if (anchors_first) {
    throw ConfigError("dynamic.model: " + file + ": output '" + box_output_ + "' is " + shape0 +
                      ", anchors first (the YOLOX / YOLOv5 layout, which needs a grid decode Stillpoint does "
                      "not have); expected " +
                      expected);
  }
  class_count_ = out0.size[1] - kBoxRows - mask_rows;
  if (class_count_ != static_cast<int>(kCocoClassCount)) {
    throw ConfigError("dynamic.model: " + file + ": output '" + box_output_ + "' " + shape0 + " means " +
                      std::to_string(class_count_) +
                      " classes; expected the 80 COCO classes that dynamic.classes "
                      "names (" +
                      expected + ")");
  }
}

namespace {
cv::Mat bgr_of(const cv::Mat& image) {
  if (image.channels() == 3) return image;
  cv::Mat colour;
  cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  return colour;
}
}  // namespace

std::vector<cv::Mat> YoloSegMasker::forward(const cv::Mat& colour, const LetterboxGeometry& g) {
  net_.setInput(cv::dnn::blobFromImage(letterbox(colour, input_, g), 1.0 / 255.0, input_, cv::Scalar(), true, false));
  std::vector<cv::Mat> outputs;
  std::vector<std::string> names{box_output_};
  if (has_masks()) names.push_back(prototype_output_);
  net_.forward(outputs, names);
  return outputs;
}

std::vector<std::pair<std::string, cv::Mat>> YoloSegMasker::raw_outputs(const cv::Mat& image_bgr) {
  const cv::Mat colour = bgr_of(image_bgr);
  const std::vector<cv::Mat> outputs = forward(colour, letterbox_geometry(colour.size(), input_));
  std::vector<std::pair<std::string, cv::Mat>> named{{box_output_, outputs[0]}};
  if (has_masks()) named.emplace_back(prototype_output_, outputs[1]);
  return named;
}

Segmentation YoloSegMasker::segment(const cv::Mat& image_bgr) {
  const auto started = std::chrono::steady_clock::now();
  const cv::Mat colour = bgr_of(image_bgr);
  const LetterboxGeometry g = letterbox_geometry(colour.size(), input_);
  const std::vector<cv::Mat> outputs = forward(colour, g);
  Segmentation result;
  result.instances =
      decode_yolo_seg(outputs[0], has_masks() ? outputs[1] : cv::Mat(), g, colour.size(), input_, options_);
  result.dynamic_mask = cv::Mat::zeros(colour.size(), CV_8UC1);
  for (const Instance& instance : result.instances) result.dynamic_mask |= instance.mask;
  result.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace sp
