# The simulator's `--camera kinect` RGB-D camera (`stillpoint sim --camera kinect`, used by the
# handheld scenario): TUM fr1's Kinect v1 colour intrinsics without the distortion, 640x480 at
# 30 Hz, depth 0.5-5 m, ORB-SLAM's virtual baseline for it (0.08 m). The same camera as the
# camera.yaml a generated sequence carries, plus the masking section (for benchmarks).
dataset:
  layout: tum
camera:
  type: rgbd
  width: 640                  # [px]
  height: 480                 # [px]
  fps: 30.0                   # [Hz]
  fx: 517.306                 # [px]
  fy: 516.469                 # [px]
  cx: 318.643                 # [px]
  cy: 255.314                 # [px]
  depth_near: 0.5             # [m] the simulated sensor's range
  depth_far: 5.0              # [m]
  depth_factor: 5000.0        # raw depth units per metre (16-bit PNG)
  virtual_baseline: 0.08      # [m] = the simulated stereo baseline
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
