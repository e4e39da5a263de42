#pragma once
// One frame as tracking sees it: its features (outside the dynamic mask), their depth, and its
// words once place recognition needed them.
#include <cstddef>

#include "core/timestamp.h"
#include "feature/measurements.h"
#include "feature/orb_extractor.h"
#include "place/bow_vector.h"

namespace sp {

struct TrackingFrame {
  std::size_t index = 0;
  Timestamp stamp;
  FeatureSet features;
  DepthMeasurements depth;
  std::size_t mapping_queue = 0;  // keyframes waiting for local mapping when this frame arrived
  // Its mask was carried from an older frame's segmentation (async) and dynamic.hold_late_points
  // is on: people may have moved past the mask, so a keyframe made from it keeps its new points
  // out of tracking until its own segmentation arrives (KeyFrame::awaiting_mask).
  bool mask_pending = false;
  // Features the motion check gave back from masked regions it judged still
  // (dynamic/motion_check.h): per keypoint, the region it came from, -1 for an ordinary feature
  // (empty: none given back). Such a region's matches must agree with the pose the ordinary
  // features give alone; a region fewer than `provisional_min_agreeing` of whose matches agree has
  // started to move, and its matches leave the frame (Tracker::drop_contradicted).
  std::vector<int> provisional;
  double provisional_min_agreeing = 0.5;
  // Filled by Tracker when a keyframe or a relocalisation needs them (empty until then).
  BowVector bow;
  FeatureVector words;
  bool has_words = false;
};

}  // namespace sp
