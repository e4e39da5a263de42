# KITTI odometry, sequences 04-12: rectified grey stereo (image_0 = left, image_1 = right), ~10 Hz.
# From the sequences' calib.txt: P0 gives fx = fy, cx, cy; baseline = -P1[0,3] / P1[0,0].
dataset:
  layout: kitti               # times.txt + image_0/ + image_1/
  on_bad_frame: stop          # fail on a missing or corrupt frame
camera:
  type: stereo                # left + right pair
  width: 1226                 # [px]
  height: 370                 # [px]
  fps: 10.0                   # [Hz]
  fx: 707.0912               # [px]
  fy: 707.0912               # [px]
  cx: 601.8873               # [px]
  cy: 183.1104               # [px]
  rectified: true             # KITTI publishes rectified pairs
  baseline: 0.5371506           # [m]
  depth_near: 0.5             # [m]
  depth_far: 40.0             # [m] ORB-SLAM's close/far split for KITTI is 40 baselines (~21 m); beyond 40 m stereo depth is too uncertain
orb:
  n_features: 2000            # features per image (ORB-SLAM's KITTI setting)
  scale_factor: 1.2           # pyramid scale step
  levels: 8                   # pyramid levels
  ini_fast: 20                # FAST threshold tried first
  min_fast: 7                 # fallback FAST threshold
dynamic:
  enabled: true               # on by default; run unmasked with --set dynamic.enabled=false
  model: ../../shared/models/yolo11n-seg-320-dq.onnx  # relative to this file; 320: the measured default (docs/BENCHMARKS.md)
  classes: [person, bicycle, car, motorcycle, bus, truck]  # parked cars are masked too (as DynaSLAM does)
  input_width: 320            # [px] network input; images are letterboxed into it
  input_height: 320           # [px] (yolo11n-seg-480x640-dq.onnx: 640 x 480, no padding for 640x480)
  dilation_px: 5              # [px] masks grow by this much (measured: docs/BENCHMARKS.md)
  motion_check: off           # instances: give tracking the people the check confirms still; full: also mask unlabelled movers by depth (docs/BENCHMARKS.md, "Motion check")
place:
  vocabulary: vocabulary/stillpoint_k10L4.spvoc  # place recognition (relocalisation); ORB-SLAM's ORBvoc.txt works too
