# YOLO11n-seg input size (320, 480x640, 640) and mask dilation, sync policy (--sequential).
#   .venv/bin/stillpoint bench configs/bench/masking_models.yaml --out out/bench/masking_models --jobs 2
name: masking_models
repeats: 1
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: sim_dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: fr1_rpy_walker
    dataset: ../../out/bench/seq/fr1_rpy_walker
    config: ../tum_fr1.yaml
  - name: bonn_crowd
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
configurations:
  # Each entry names its model and input; `set:` paths are relative to this file.
  - name: yolo320
    set: {dynamic.enabled: true, dynamic.model: ../../../shared/models/yolo11n-seg-320-dq.onnx, dynamic.input_width: 320, dynamic.input_height: 320}
  - name: yolo480x640
    set: {dynamic.enabled: true, dynamic.model: ../../../shared/models/yolo11n-seg-480x640-dq.onnx, dynamic.input_width: 640, dynamic.input_height: 480}
  - name: yolo640
    set: {dynamic.enabled: true, dynamic.model: ../../../shared/models/yolo11n-seg-640-dq.onnx, dynamic.input_width: 640, dynamic.input_height: 640}
  # Dilation with the default model: configs/bench/masking_dilation.yaml.
