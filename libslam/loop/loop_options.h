#pragma once
// Options of the `loop` config section: loop detection, verification, correction and global
// bundle adjustment (loop/loop_detector.h, loop/loop_closer.h).
#include <string>

#include "core/options.h"

namespace sp {

struct LoopOptions {
  bool enabled = true;  // detect and close loops (needs place.vocabulary)
  // Detection: database candidates outside the keyframe's covisible neighbourhood that score at
  // least as well as its weakest covisible neighbour (grouped like place.* queries).
  int min_keyframes = 12;         // keyframes a map needs before loops are looked for
  int keyframes_after_loop = 10;  // keyframes after a loop before the next one is looked for
  int max_candidates = 3;         // candidates verified per keyframe
  // Geometric verification of a candidate.
  int min_word_matches = 20;       // BoW-guided point matches to try the similarity RANSAC
  int ransac_iterations = 300;     // similarity hypotheses at most
  int min_ransac_inliers = 15;     // RANSAC inliers to go on to the guided search
  double search_radius_px = 10.0;  // guided search over the candidate's covisible window [px per level scale]
  int window_keyframes = 10;       // covisible keyframes of the candidate whose points are searched
  int min_inliers = 60;            // pose inliers after the guided search to accept a candidate
  // Plausibility: a loop's correction cannot exceed the drift the path since the candidate could
  // have accumulated (drift_floor_m + max_drift_ratio x path length between the two keyframes). Two
  // places that look alike, geometry included (identical rooms), are far apart along the path.
  double max_drift_ratio = 0.1;  // correction [m] per metre travelled, at most
  double drift_floor_m = 0.3;    // correction allowed however short the path
  // Confirmation (ORB-SLAM3's scheme): the candidate must also explain covisible neighbours of the
  // keyframe (no waiting for later detections); what is not confirmed at once is retried with the
  // next keyframes.
  int confirmations = 2;         // neighbours (or next keyframes) that must confirm
  int confirm_min_inliers = 40;  // pose inliers a confirming keyframe needs
  int pending_keyframes = 5;     // next keyframes a candidate may be confirmed with
  // Correction.
  int strong_covisibility = 100;  // covisibility edges of at least this weight enter the essential graph
  int essential_graph_iterations = 20;
  bool global_ba = true;  // global bundle adjustment after a correction (its own thread)
  int global_ba_iterations = 10;
  // Map merging (loop/map_merger.h): a keyframe that sees a place of another map of the atlas joins
  // the two maps. With merging on, tracking in a map started after a loss no longer tries the
  // other maps every frame (place.other_maps_every): a return there would leave the new map apart.
  bool merge = true;
  int merge_min_keyframes = 6;  // keyframes a map needs before it looks for other maps
  // A confirming keyframe's refined pose may differ from the one the merge's correction implies by
  // this much at most (loop/loop_detector.h).
  double merge_confirm_max_m = 0.15;
  double merge_confirm_max_deg = 5.0;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, Spec("detect and close loops (needs place.vocabulary)"));
    v("min_keyframes", min_keyframes, Spec("keyframes a map needs before loop detection").range(3, 100000));
    v("keyframes_after_loop", keyframes_after_loop, Spec("keyframes between two loops at least").range(0, 100000));
    v("max_candidates", max_candidates, Spec("candidates verified per keyframe").range(1, 100));
    v("min_word_matches", min_word_matches, Spec("BoW matches to try the similarity RANSAC").range(3, 10000));
    v("ransac_iterations", ransac_iterations, Spec("similarity RANSAC hypotheses").range(1, 100000));
    v("min_ransac_inliers", min_ransac_inliers, Spec("RANSAC inliers to go on").range(3, 10000));
    v("search_radius_px", search_radius_px, Spec("guided search radius [px per level scale]").positive());
    v("window_keyframes", window_keyframes, Spec("candidate's covisible keyframes searched").range(0, 100));
    v("min_inliers", min_inliers, Spec("inliers to accept a loop candidate").range(3, 10000));
    v("max_drift_ratio", max_drift_ratio,
      Spec("largest correction per metre travelled since the candidate").non_negative());
    v("drift_floor_m", drift_floor_m, Spec("correction allowed however short the path [m]").non_negative());
    v("confirmations", confirmations, Spec("neighbour or later keyframes that must confirm").range(0, 20));
    v("confirm_min_inliers", confirm_min_inliers, Spec("inliers of a confirming keyframe").range(3, 10000));
    v("pending_keyframes", pending_keyframes, Spec("later keyframes a candidate may be confirmed with").range(0, 100));
    v("strong_covisibility", strong_covisibility,
      Spec("covisibility weight of essential-graph edges").range(1, 100000));
    v("essential_graph_iterations", essential_graph_iterations, Spec("essential-graph iterations").range(1, 1000));
    v("global_ba", global_ba, Spec("global bundle adjustment after a loop correction"));
    v("global_ba_iterations", global_ba_iterations, Spec("global BA iterations").range(1, 1000));
    v("merge", merge, Spec("merge maps that see the same place (needs loop.enabled)"));
    v("merge_min_keyframes", merge_min_keyframes, Spec("keyframes a map needs before merging").range(2, 100000));
    v("merge_confirm_max_m", merge_confirm_max_m, Spec("merge confirmations: pose deviation allowed [m]").positive());
    v("merge_confirm_max_deg", merge_confirm_max_deg,
      Spec("merge confirmations: rotation deviation allowed [deg]").positive());
  }
  void check(Issues& issues, const std::string& prefix) const;
};

}  // namespace sp
