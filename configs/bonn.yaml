# Bonn RGB-D Dynamic dataset (Palazzolo et al., IROS 2019), e.g. rgbd_bonn_crowd: TUM-style layout.
# Intrinsics as published for the dataset. The dataset page also lists small distortion
# coefficients; they are left at zero here (not verified on this data; see
# ../shared/datasets/bonn_crowd_busy100/PROVENANCE.md). Ground truth is the mocap marker's pose:
# evaluation must apply the documented marker-to-camera correction.
dataset:
  layout: tum                 # rgb.txt + depth.txt + groundtruth.txt
  association_max_dt: 0.02    # [s] max |t_rgb - t_depth| of an rgb/depth pair
  on_bad_frame: stop          # fail on a missing or corrupt frame
camera:
  type: rgbd                  # colour + registered depth
  width: 640                  # [px]
  height: 480                 # [px]
  fps: 30.0                   # [Hz]
  fx: 542.822841              # [px]
  fy: 542.576870              # [px]
  cx: 315.593520              # [px]
  cy: 237.756098              # [px]
  depth_factor: 5000.0        # raw depth units per metre
  virtual_baseline: 0.08      # [m] virtual stereo baseline for RGB-D points
  depth_near: 0.1             # [m]
  depth_far: 8.0              # [m]
orb:
  n_features: 1000            # features per frame
  scale_factor: 1.2           # pyramid scale step
  levels: 8                   # pyramid levels
  ini_fast: 20                # FAST threshold tried first
  min_fast: 7                 # fallback FAST threshold
dynamic:
  enabled: true               # on by default; run unmasked with --set dynamic.enabled=false
  model: ../../shared/models/yolo11n-seg-320-dq.onnx  # relative to this file; 320: the measured default (docs/BENCHMARKS.md)
  classes: [person]           # COCO names treated as dynamic
  input_width: 320            # [px] network input; images are letterboxed into it
  input_height: 320           # [px] (yolo11n-seg-480x640-dq.onnx: 640 x 480, no padding for 640x480)
  dilation_px: 5              # [px] masks grow by this much (measured: docs/BENCHMARKS.md)
  motion_check: off           # instances: give tracking the people the check confirms still; full: also mask unlabelled movers by depth (docs/BENCHMARKS.md, "Motion check")
place:
  vocabulary: vocabulary/stillpoint_k10L4.spvoc  # place recognition (relocalisation); ORB-SLAM's ORBvoc.txt works too
