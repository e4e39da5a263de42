#pragma once
// Options of the `dynamic` config section: which pixels are masked as potentially moving.
// Defaults follow the reference (YOLO11-ORBSLAM3): confidence 0.5, NMS IoU 0.6, mask threshold 0.5,
// 640 input, people only; dilation and the async settings are Stillpoint's measured choices
// (docs/BENCHMARKS.md, "Dynamic masking"). The configs use the 320 model (same accuracy, 1/3 of
// the time).
#include <string>
#include <vector>

#include "core/options.h"

namespace sp {

enum class MaskSource {
  Yolo,    // YOLO-seg ONNX model run with OpenCV DNN
  Folder,  // one PNG mask per frame from a folder (e.g. the simulator's ground truth)
  None,    // no masking
};
const EnumNames<MaskSource>& enum_names(MaskSource);

enum class MaskPolicy {
  Sync,   // each frame waits for its own mask
  Async,  // segmentation runs on the newest frame in its own thread; tracking never waits
};
const EnumNames<MaskPolicy>& enum_names(MaskPolicy);

enum class MaskPropagation {
  Dense,   // carry an older mask frame by frame along dense optical flow (dynamic/mask_propagator.h)
  Sparse,  // move each instance by a similarity fitted to sparse optical flow
  None,    // use the older mask where it was
};
const EnumNames<MaskPropagation>& enum_names(MaskPropagation);

enum class MotionCheckMode {
  Off,        // every masked pixel stays masked
  Instances,  // each masked region is judged moving or static from its own features (dynamic/motion_check.h)
  Full,       // instances, and unlabelled things that move found by their depth (dynamic/mover_check.h)
};
const EnumNames<MotionCheckMode>& enum_names(MotionCheckMode);

// Thresholds of the instance motion check (dynamic/motion_check.h says what each one decides).
// A region's "found share": of its points of an earlier frame that project into view, those seen
// again where a still point would be; it is compared with the background's found share at the
// same baseline.
struct MotionCheckOptions {
  int baseline_frames = 5;           // the earlier frame for moving evidence (and static evidence)
  int static_baseline_frames = 30;   // static evidence also needs agreement with this many frames back
  int min_points = 8;                // fewer points projected into view: no evidence either way
  double static_share = 0.8;         // found share at least this x the background's: static evidence
  double moving_share = 0.5;         // found share below this x the background's: moving evidence
  int confirm_frames = 10;           // consecutive static evidence before a region's features are used
  int moving_frames = 2;             // consecutive moving evidence before a used region is masked again
  double gate_px = 2.8;              // found again: within this residual norm (u, v, u_R) [px], at every level
  int max_descriptor_distance = 50;  // Hamming distance of a feature seen again
  double min_track_overlap = 0.3;    // IoU for a region to continue a region of the previous frame
  int min_region_px = 64;            // smaller regions are not judged (they stay masked)
  // A used region fewer of whose tracked matches than this share agree with the pose of the
  // features outside the mask alone is moving from that frame on, without waiting for evidence
  // (0: never): a person who starts to walk pulls the pose along before projection shows it.
  double min_agreeing_share = 0.5;

  template <class V>
  void visit(V& v) {
    v("baseline_frames", baseline_frames, Spec("compare a region's points with the frame this many back").range(1, 60));
    v("static_baseline_frames", static_baseline_frames,
      Spec("static evidence also needs agreement with the frame this many back (<= baseline_frames: not)")
          .range(1, 300));
    v("min_points", min_points, Spec("points projected into view needed for evidence").range(1, 10000));
    v("static_share", static_share,
      Spec("found share, relative to the background's, for static evidence").range(0.0, 10.0));
    v("moving_share", moving_share,
      Spec("found share, relative to the background's, below which a region moves").range(0.0, 10.0));
    v("confirm_frames", confirm_frames,
      Spec("consecutive static frames before a region's features are used").range(1, 1000));
    v("moving_frames", moving_frames,
      Spec("consecutive moving frames before a used region is masked again").range(1, 1000));
    v("gate_px", gate_px,
      Spec("a point is found again within this residual norm (u, v, u_R) [px], at every pyramid level").min(0.0, true));
    v("max_descriptor_distance", max_descriptor_distance,
      Spec("Hamming distance of a feature seen again").range(0, 256));
    v("min_track_overlap", min_track_overlap,
      Spec("IoU for a region to continue the previous frame's").range(0.0, 1.0));
    v("min_region_px", min_region_px, Spec("smallest region judged [px]").range(1, 100000000));
    v("min_agreeing_share", min_agreeing_share,
      Spec("share of a used region's matches that must agree with the background's pose (0: no test)").range(0.0, 1.0));
  }
  void check(Issues& issues, const std::string& prefix) const;
};

// Thresholds of the depth test for unlabelled movers (dynamic/mover_check.h says what each decides).
struct MoverCheckOptions {
  int baseline_frames = 5;         // the current depth is compared with the depth of this many frames back
  int long_baseline_frames = 30;   // ... and of this many (slow movers); <= baseline_frames: one baseline
  int scale = 4;                   // depth images are compared at 1/scale of the image's resolution
  double tolerance_m = 0.04;       // a depth is farther than expected beyond tolerance_m + tolerance_per_m2 z^2
  double tolerance_per_m2 = 0.01;  // the depth noise's growth with the square of the depth [1/m]
  int neighbourhood_px = 4;        // the earlier frame's nearest depth within this radius [image px]
  int min_region_px = 600;         // smaller groups of moved pixels are noise [image px]
  int grow_px = 64;                // a region grows over its surface up to this far [image px] ...
  double grow_depth_m = 0.15;      // ... into depths this near the region's median depth [m]
  double max_moved_share = 0.3;    // a baseline whose moved share is larger has poses too poor to judge
  double min_overlap = 0.1;        // a baseline is judged only if this share of the cells is seen in both frames
  int see_through_frames = 2;      // a map point seen through this many frames in a row leaves the map
  int carry_margin_px = 8;   // the mask carried to the next frame (moved by the predicted rotation) grows this much
  double max_depth_m = 6.0;  // depths beyond this are too noisy to judge [m]

  template <class V>
  void visit(V& v) {
    v("baseline_frames", baseline_frames, Spec("compare the depth with the frame this many back").range(1, 60));
    v("long_baseline_frames", long_baseline_frames,
      Spec("and with the frame this many back (<= baseline_frames: not)").range(1, 300));
    v("scale", scale, Spec("depth images are compared at 1/scale of the image's resolution").range(1, 8));
    v("tolerance_m", tolerance_m, Spec("depth tolerance at zero depth [m]").min(0.0, true));
    v("tolerance_per_m2", tolerance_per_m2, Spec("depth tolerance's growth with depth squared [1/m]").min(0.0));
    v("neighbourhood_px", neighbourhood_px,
      Spec("the earlier frame's nearest depth within this radius is compared [px]").range(0, 50));
    v("min_region_px", min_region_px, Spec("smallest region of moved pixels kept [px]").range(1, 100000000));
    v("grow_px", grow_px, Spec("a region grows over its surface up to this far [px]").range(0, 1000));
    v("grow_depth_m", grow_depth_m, Spec("pixels within this of a region's median depth join it [m]").min(0.0, true));
    v("max_moved_share", max_moved_share,
      Spec("a baseline gives no evidence when more than this share of the compared depths moved in (poor poses)")
          .range(0.0, 1.0));
    v("min_overlap", min_overlap,
      Spec("a baseline is judged only if this share of the frame's depth is seen in both frames").range(0.0, 1.0));
    v("see_through_frames", see_through_frames,
      Spec("a map point seen through in this many consecutive frames leaves the map").range(1, 1000));
    v("max_depth_m", max_depth_m, Spec("depths beyond this are not judged [m]").min(0.0, true));
    v("carry_margin_px", carry_margin_px,
      Spec("the mover mask carried to the next frame (moved by the predicted rotation) grows this much [px]")
          .range(0, 200));
  }
  void check(Issues& /*issues*/, const std::string& /*prefix*/) const {}  // no rule across fields
};

struct DynamicOptions {
  bool enabled = true;                                   // mask dynamic objects (the opt-out: false)
  MaskSource source = MaskSource::Yolo;                  // where masks come from
  ConfigPath model;                                      // YOLO-seg ONNX file (relative to the config file)
  ConfigPath mask_folder;                                // folder source: PNG masks named like the frames
  MaskPolicy policy = MaskPolicy::Sync;                  // sync or async segmentation
  std::vector<std::string> classes{"person"};            // COCO class names treated as dynamic
  double confidence = 0.5;                               // minimum class score of a detection
  double nms_iou = 0.6;                                  // IoU above which the weaker box is suppressed
  double mask_threshold = 0.5;                           // sigmoid(coefficients . prototypes) threshold
  int input_width = 640;                                 // network input width [px], multiple of 32
  int input_height = 640;                                // network input height [px], multiple of 32
  int dilation_px = 5;                                   // grow masks by this many pixels
  MaskPropagation propagation = MaskPropagation::Dense;  // async: how an older mask reaches the frame
  int sequential_lag_frames = 4;                         // async in --sequential runs: frames a mask arrives late
  int segment_interval_frames = 1;                       // async: frames between the starts of two segmentations
  double async_margin_per_frame = 2.0;                   // async: an older mask grows this much per frame of age [px]
  bool hold_late_points = false;  // async: a keyframe's new points wait for its own segmentation (off: measured mixed)
  MotionCheckMode motion_check = MotionCheckMode::Off;  // judge masked regions moving or static
  MotionCheckOptions check_options;                     // the `check` subsection
  MoverCheckOptions mover_options;                      // the `movers` subsection (motion_check: full)

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, Spec("mask dynamic objects"));
    v("source", source, Spec("mask source: yolo, folder or none"));
    v("model", model, Spec("YOLO-seg ONNX model, relative to this file"));
    v("mask_folder", mask_folder, Spec("folder of per-frame PNG masks, relative to this file"));
    v("policy", policy, Spec("segmentation policy: sync or async"));
    v("classes", classes, Spec("COCO class names treated as dynamic"));
    v("confidence", confidence, Spec("minimum detection score").range(0.0, 1.0));
    v("nms_iou", nms_iou, Spec("non-maximum suppression IoU").range(0.0, 1.0));
    v("mask_threshold", mask_threshold, Spec("mask probability threshold").range(0.0, 1.0));
    v("input_width", input_width, Spec("network input width [px], multiple of 32").range(32, 4096));
    v("input_height", input_height, Spec("network input height [px], multiple of 32").range(32, 4096));
    v("dilation_px", dilation_px, Spec("mask dilation [px]").range(0, 200));
    v("propagation", propagation, Spec("async: how an older mask is carried to the frame: dense, sparse or none"));
    v("sequential_lag_frames", sequential_lag_frames,
      Spec("async policy in --sequential runs: a segmentation arrives this many frames after its frame "
           "(deterministic stand-in for the threaded lag; 4 = the 320 model's ~110 ms at 30 Hz)")
          .range(0, 1000));
    v("segment_interval_frames", segment_interval_frames,
      Spec("async: the segmentation worker starts a frame only this many frames after the last one it started "
           "(1: whenever it is free; a keyframe's frame starts as soon as the worker is free)")
          .range(1, 1000));
    v("async_margin_per_frame", async_margin_per_frame,
      Spec("async: an older mask grows by this many pixels per frame of its age").range(0.0, 50.0));
    v("hold_late_points", hold_late_points,
      Spec("async: tracking does not use the points of a keyframe made under a carried mask until its own "
           "segmentation arrives (docs/BENCHMARKS.md: better on Bonn, worse on two other cells; off)"));
    v("motion_check", motion_check,
      Spec("off: masked regions stay masked; instances: a region whose features agree with the camera's motion is "
           "used once confirmed static (dynamic/motion_check.h); full: instances, and unlabelled things that move "
           "are found by their depth and masked (dynamic/mover_check.h)"));
    v.section("check", check_options, "thresholds of the motion check");
    v.section("movers", mover_options, "thresholds of the depth test for unlabelled movers (motion_check: full)");
  }
  void check(Issues& issues, const std::string& prefix) const;
};

}  // namespace sp
