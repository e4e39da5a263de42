#pragma once
// Where the segmentation of a frame comes from. A source turns one frame into instances and the
// union mask of the dynamic classes; when that mask reaches the extractor (sync or async, with
// propagation and dilation) is decided by DynamicMasker (dynamic/dynamic_masker.h).
//   - YoloSegMasker (dynamic/yolo_masker.h): YOLO-seg (or YOLO detection: box masks) through
//     OpenCV DNN.
//   - FolderMasks: one PNG per frame, named like the frame's image file (the simulator's
//     ground-truth instance masks, or masks computed offline); each distinct non-zero value is
//     one instance.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "dynamic/dynamic_options.h"

namespace sp {

struct Instance {
  int class_id = -1;       // COCO id; -1 when the source has no classes (mask folders)
  std::string class_name;  // COCO name, or "mask <value>" for folder masks
  float score = 0.0f;
  cv::Rect2f box;  // image pixels
  cv::Mat mask;    // CV_8UC1, 255 inside, image size
};

struct Segmentation {
  std::vector<Instance> instances;  // the dynamic ones only, best score first
  cv::Mat dynamic_mask;             // union of the instances' masks (CV_8UC1, 255 = dynamic), undilated
  double milliseconds = 0.0;        // time the source took
};

// One frame as a source sees it.
struct FrameImage {
  std::size_t index = 0;       // frame index in the dataset
  std::filesystem::path path;  // the primary image file (folder masks are named after it)
  cv::Mat image;               // BGR or grey, in the geometry the features are extracted in
  cv::Mat grey;                // its grey version when the caller has one (else made when needed)
};

class MaskSourceBase {
 public:
  virtual ~MaskSourceBase() = default;
  virtual Segmentation segment(const FrameImage& frame) = 0;
};

class FolderMasks final : public MaskSourceBase {
 public:
  explicit FolderMasks(std::filesystem::path folder);
  // Throws DatasetError when the mask file is missing, unreadable or of the wrong size.
  Segmentation segment(const FrameImage& frame) override;

 private:
  std::filesystem::path folder_;
};

// The source the `dynamic` section asks for; nullptr when masking is off. Throws ConfigError for
// a source that cannot be opened (the message names the key and file).
std::unique_ptr<MaskSourceBase> make_mask_source(const DynamicOptions& options);

}  // namespace sp
