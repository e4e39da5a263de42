# TUM RGB-D Freiburg 1 sequences (fr1/*): Kinect v1 'freiburg1'.
# Intrinsics and distortion: TUM RGB-D benchmark, "Intrinsic Camera Calibration of the Kinect"
# (the colour camera; depth images are registered to it). Depth PNGs are 16-bit, 5000 units per metre.
dataset:
  layout: tum                 # rgb.txt + depth.txt + groundtruth.txt
  association_max_dt: 0.02    # [s] max |t_rgb - t_depth| of an rgb/depth pair (TUM associate.py default)
  on_bad_frame: stop          # fail on a missing or corrupt frame (skip: warn, count, continue)
camera:
  type: rgbd                  # colour + registered depth
  width: 640                  # [px]
  height: 480                 # [px]
  fps: 30.0                   # [Hz] Kinect v1 frame rate
  fx: 517.306408                # [px] focal length along x
  fy: 516.469215                # [px] focal length along y
  cx: 318.643040                # [px] principal point x
  cy: 255.313989                # [px] principal point y
  k1: 0.262383                  # radial distortion (r^2)
  k2: -0.953104                  # radial distortion (r^4)
  p1: -0.005358                  # tangential distortion
  p2: 0.002628                  # tangential distortion
  k3: 1.163314                  # radial distortion (r^6)
  depth_factor: 5000.0        # raw depth units per metre (TUM 16-bit PNG)
  virtual_baseline: 0.08      # [m] virtual stereo baseline for RGB-D points (ORB-SLAM's bf = 40 at fx ~ 517)
  depth_near: 0.1             # [m] nearer depths are treated as missing
  depth_far: 8.0              # [m] Kinect v1 depth is unreliable beyond ~8 m
orb:
  n_features: 1000            # features per frame (the reference's TUM setting)
  scale_factor: 1.2           # pyramid scale step
  levels: 8                   # pyramid levels
  ini_fast: 20                # FAST threshold tried first
  min_fast: 7                 # FAST threshold for cells where ini_fast finds nothing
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
