# The simulated camera of Stillpoint's scenario generator (`stillpoint sim`), the reference's
# Gazebo camera: 540x540 at 30 Hz, fx = fy = 477.225, cx = cy = 270.5, no distortion, depth
# 0.05-10 m, stereo baseline 0.07 m. RGB-D output is written in the TUM layout.
dataset:
  layout: tum
  on_bad_frame: stop          # generated data has no bad frames: any is a bug
camera:
  type: rgbd
  width: 540                  # [px]
  height: 540                 # [px]
  fps: 30.0                   # [Hz]
  fx: 477.225                 # [px]
  fy: 477.225                 # [px]
  cx: 270.5                   # [px]
  cy: 270.5                   # [px]
  depth_near: 0.05            # [m] the simulated sensor's range
  depth_far: 10.0             # [m]
  depth_factor: 5000.0        # raw depth units per metre (16-bit PNG)
  virtual_baseline: 0.07      # [m] virtual stereo baseline = the simulated stereo baseline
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
