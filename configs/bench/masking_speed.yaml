# Async masking in threaded runs: input size and OpenCV thread count, paced like a live 30 Hz
# camera (realtime) and as fast as possible (threaded: throughput).
#   .venv/bin/stillpoint bench configs/bench/masking_speed.yaml --out out/bench/masking_speed --jobs 1
name: masking_speed
repeats: 2
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: sim_dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: bonn_crowd
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
configurations:
  # `set:` paths are relative to this file.
  - name: async480x640_live
    mode: realtime
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.model: ../../../shared/models/yolo11n-seg-480x640-dq.onnx, dynamic.input_width: 640, dynamic.input_height: 480}
  - name: async480x640_live_1thread
    mode: realtime
    args: [--threads, 1]
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.model: ../../../shared/models/yolo11n-seg-480x640-dq.onnx, dynamic.input_width: 640, dynamic.input_height: 480}
  - name: async320_live
    mode: realtime
    set: {dynamic.enabled: true, dynamic.policy: async}
  - name: async320_live_1thread
    mode: realtime
    args: [--threads, 1]
    set: {dynamic.enabled: true, dynamic.policy: async}
  - name: async480x640_fast
    mode: threaded
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.model: ../../../shared/models/yolo11n-seg-480x640-dq.onnx, dynamic.input_width: 640, dynamic.input_height: 480}
  - name: async320_fast
    mode: threaded
    set: {dynamic.enabled: true, dynamic.policy: async}
  - name: off_fast
    mode: threaded
    set: {dynamic.enabled: false}
