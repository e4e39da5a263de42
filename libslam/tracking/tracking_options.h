#pragma once
// Options of the `tracking` config section: when tracking is trusted, and when a keyframe is made.
#include <string>

#include "core/options.h"

namespace sp {

struct TrackingOptions {
  int init_min_points = 100;            // features with depth needed to start a map
  double close_depth_baselines = 40.0;  // stereo: "close" points lie within this many baselines (ORB-SLAM's
                                        // ThDepth); RGB-D depth is measured, so close = camera.depth_far
  // RGB-D: close points lie nearer than this [m] (0: camera.depth_far, every measured depth).
  // ORB-SLAM uses its ThDepth here too (40 virtual baselines, 3.2 m on a Kinect); measured on the
  // handheld scenario (docs/BENCHMARKS.md "Fast handheld motion").
  double rgbd_close_depth = 0.0;
  double motion_radius_px = 7.0;     // search radius for the motion-model prediction, per level scale
  double local_map_radius_px = 3.0;  // search radius for local-map points, per level scale
  int min_motion_matches = 20;       // fewer: fall back to the reference keyframe
  // Inliers of the first pose estimate (motion model or reference keyframe) to go on to the
  // local-map search (fewer: the next fallback). 0: min_motion_matches, the inliers gated like the
  // matches. ORB-SLAM gates at 10 here and lets the local map's min_inliers decide.
  int min_initial_inliers = 0;
  // The motion-model search keeps only matches whose keypoint orientation changed like most
  // others' since the last frame (ORB-SLAM's rotation-consistency check in frame-to-frame tracking).
  bool motion_rotation_check = false;
  // A prior pulling each tracked pose towards the constant-velocity prediction, this tight per
  // frame (optim/pose_prior.h); 0 for either: no prior.
  double motion_prior_rotation_deg = 0.0;
  double motion_prior_translation_m = 0.0;
  // The constant-velocity model scales the last step by the frames' time stamps (else: one step
  // per frame, ORB-SLAM's model).
  bool motion_model_by_stamps = false;
  int min_inliers = 30;             // fewer after the local map: the frame is lost
  int lost_after_frames = 30;       // recently lost this long (1 s at 30 Hz): start a new map
  int motion_model_after_loss = 1;  // lost frames after which the motion model still predicts
  int local_keyframes = 10;         // covisible keyframes added to the local map per matched one
  // Keyframes in the local map at most, those seeing most matched points first (0: no cap). 20
  // measured against 40 and none (docs/BENCHMARKS.md "Live speed"): same accuracy, half the
  // local-map search after two laps of the 3000-frame route; short sequences rarely reach it.
  int local_map_keyframes = 20;
  // Keyframe policy (ORB-SLAM's for stereo/RGB-D, named): a new keyframe when the frame tracks
  // fewer than `keyframe_tracked_ratio` of the reference keyframe's points, or when it tracks fewer
  // than `keyframe_close_tracked` close points while `keyframe_close_untracked` close features
  // have no map point; and at the latest after `keyframe_max_frames` frames; but never while
  // `keyframe_max_queued` keyframes still wait for local mapping (the mapping queue's state).
  double keyframe_tracked_ratio = 0.75;
  // The reference keyframe's points the ratio counts: those of this observation weight
  // (Map::observation_weight) when > 0; 0: those seen by 3 keyframes (the rule of counting
  // keyframes; 6 is three keyframes with depth, ORB-SLAM's weighted rule is 3). While the map has at
  // most two keyframes every point seen twice counts.
  int keyframe_reference_weight = 0;
  // Also a keyframe when the tracked map points lie in fewer than this share of the image's 4 x 4
  // cells that hold features (0: off): a turn leaves the mapped part of the view, and a frame
  // tracked on one side only is poorly determined along rotation + sideways translation.
  double keyframe_min_coverage = 0.0;
  int keyframe_close_tracked = 100;
  int keyframe_close_untracked = 70;
  int keyframe_max_frames = 10;       // measured: 30 lost the simulated route's first sharp turn
  int keyframe_new_points_min = 100;  // close points created with each keyframe (at least)
  int keyframe_max_queued = 3;        // threaded mode: no new keyframe while this many wait for mapping

  template <class V>
  void visit(V& v) {
    v("init_min_points", init_min_points, Spec("features with depth to start a map").range(10, 10000));
    v("close_depth_baselines", close_depth_baselines, Spec("close-point depth in baselines").positive());
    v("rgbd_close_depth", rgbd_close_depth,
      Spec("RGB-D close-point depth [m] (0: camera.depth_far)").range(0.0, 1000.0));
    v("motion_radius_px", motion_radius_px, Spec("motion-model search radius [px per level scale]").positive());
    v("local_map_radius_px", local_map_radius_px, Spec("local-map search radius [px per level scale]").positive());
    v("min_motion_matches", min_motion_matches, Spec("matches to accept the motion model").range(3, 10000));
    v("min_initial_inliers", min_initial_inliers,
      Spec("inliers of the first pose estimate to go on to the local map (0: min_motion_matches)").range(0, 10000));
    v("motion_rotation_check", motion_rotation_check,
      Spec("motion-model matches must agree on the keypoint orientation change"));
    v("motion_prior_rotation_deg", motion_prior_rotation_deg,
      Spec("constant-velocity prior on rotation, per frame [deg] (0: none)").range(0.0, 180.0));
    v("motion_prior_translation_m", motion_prior_translation_m,
      Spec("constant-velocity prior on translation, per frame [m] (0: none)").range(0.0, 100.0));
    v("motion_model_by_stamps", motion_model_by_stamps, Spec("constant-velocity model timed by frame stamps"));
    v("min_inliers", min_inliers, Spec("inliers to keep tracking").range(3, 10000));
    v("lost_after_frames", lost_after_frames, Spec("frames recently lost before a new map").range(1, 100000));
    v("motion_model_after_loss", motion_model_after_loss,
      Spec("lost frames after which the constant-velocity model still predicts").range(0, 100));
    v("local_keyframes", local_keyframes, Spec("covisible keyframes per matched keyframe").range(1, 100));
    v("local_map_keyframes", local_map_keyframes,
      Spec("keyframes in the local map at most, strongest first (0: no cap)").range(0, 100000));
    v("keyframe_tracked_ratio", keyframe_tracked_ratio,
      Spec("tracked share of the reference keyframe").range(0.0, 1.0));
    v("keyframe_min_coverage", keyframe_min_coverage,
      Spec("share of the image cells with features that must hold a tracked point (0: off)").range(0.0, 1.0));
    v("keyframe_reference_weight", keyframe_reference_weight,
      Spec("observation weight of the reference keyframe's points the ratio counts (0: 3 keyframes)").range(0, 200));
    v("keyframe_close_tracked", keyframe_close_tracked, Spec("close points tracked below which").range(0, 10000));
    v("keyframe_close_untracked", keyframe_close_untracked,
      Spec("untracked close features above which").range(0, 10000));
    v("keyframe_max_frames", keyframe_max_frames, Spec("frames between keyframes at most").range(1, 10000));
    v("keyframe_new_points_min", keyframe_new_points_min, Spec("close points created per keyframe").range(0, 10000));
    v("keyframe_max_queued", keyframe_max_queued,
      Spec("keyframes waiting for mapping that block new ones").range(1, 100));
  }
  void check(Issues&, const std::string&) const {}
};

}  // namespace sp
