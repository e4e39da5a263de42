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
  // Filled by Tracker when a keyframe or a relocalisation needs them (empty until then).
  BowVector bow;
  FeatureVector words;
  bool has_words = false;
};

}  // namespace sp
