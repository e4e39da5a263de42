#pragma once
// Options of the `orb` config section (the ORB extractor of the feature front-end).
// Defaults are ORB-SLAM's for 640x480 RGB-D, as used by the reference (YOLO11-ORBSLAM3).
#include <string>

#include "core/options.h"

namespace sp {

struct OrbOptions {
  int n_features = 1000;      // features per frame, over all pyramid levels
  double scale_factor = 1.2;  // scale between consecutive pyramid levels
  int levels = 8;             // pyramid levels
  int ini_fast = 20;          // FAST threshold tried first in each cell
  int min_fast = 7;           // lower FAST threshold for cells where ini_fast finds nothing

  template <class V>
  void visit(V& v) {
    v("n_features", n_features, Spec("features per frame over all levels").range(1, 100000));
    v("scale_factor", scale_factor, Spec("scale between pyramid levels").min(1.0, true).max(2.0));
    v("levels", levels, Spec("pyramid levels").range(1, 16));
    v("ini_fast", ini_fast, Spec("FAST threshold tried first per cell").range(1, 255));
    v("min_fast", min_fast, Spec("fallback FAST threshold for empty cells").range(1, 255));
  }
  void check(Issues& issues, const std::string& prefix) const {
    if (min_fast > ini_fast) {
      issues.add(key_path(prefix, "min_fast"), std::to_string(min_fast),
                 "at most ini_fast (" + std::to_string(ini_fast) + ")");
    }
  }
};

}  // namespace sp
