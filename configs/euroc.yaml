# EuRoC MAV (ASL layout, mav0/cam0 + mav0/cam1), e.g. V1_01_easy. Raw (distorted, unrectified)
# 752x480 grey pairs at 20 Hz; rectified once at start-up from the calibration below.
# Source: mav0/cam0/sensor.yaml and mav0/cam1/sensor.yaml of the dataset. right_from_left is
# T_c1_c0 = inv(T_BS(cam1)) * T_BS(cam0), computed from their T_BS extrinsics.
dataset:
  layout: euroc               # mav0/cam0/data.csv, mav0/cam1/data.csv
  on_bad_frame: stop          # fail on a missing or corrupt frame
camera:
  type: stereo                # left + right pair
  width: 752                  # [px]
  height: 480                 # [px]
  fps: 20.0                   # [Hz]
  fx: 458.654                 # [px] cam0 fu
  fy: 457.296                 # [px] cam0 fv
  cx: 367.215                 # [px] cam0 cu
  cy: 248.375                 # [px] cam0 cv
  k1: -0.28340811             # cam0 radial-tangential distortion
  k2: 0.07395907
  p1: 0.00019359
  p2: 1.76187114e-05
  k3: 0.0
  depth_near: 0.1             # [m] nearer stereo depths are rejected
  depth_far: 20.0             # [m] ~40 baselines: farther stereo depths are too uncertain
  rectified: false            # raw pair: rectify with the calibration below
  right:                      # cam1
    fx: 457.587               # [px]
    fy: 456.134               # [px]
    cx: 379.999               # [px]
    cy: 255.238               # [px]
    k1: -0.28368365
    k2: 0.07451284
    p1: -0.00010473
    p2: -3.55590700e-05
    k3: 0.0
  right_from_left: [0.999997256478, 0.002312067192, 0.000376008102, -0.110073808127,
                    -0.002317135723, 0.999898048507, 0.014089835847, 0.000399121547,
                    -0.000343393121, -0.014090668453, 0.999900662638, -0.000853702503,
                    0.0, 0.0, 0.0, 1.0]   # T_c1_c0: p_cam1 = T * p_cam0 (baseline ~0.110 m)
orb:
  n_features: 1200            # features per image (ORB-SLAM's EuRoC stereo setting)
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
