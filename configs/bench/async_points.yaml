# Async masking (the deterministic --sequential stand-in, YOLO 320) with segmentations 4 and 8
# frames late, on the dynamic sequences, from two start frames: what dynamic.hold_late_points
# (a keyframe's new points kept out of tracking until its own segmentation arrives) changes.
# docs/BENCHMARKS.md, "Holding back late points":
#   .venv/bin/stillpoint bench configs/bench/async_points.yaml --out out/bench/async_points --jobs 1
name: async_points
repeats: 1
start_frames: [0, 15]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: sim_dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: sim_dynamic_stereo
    dataset: ../../out/bench/seq/sim_dynamic_stereo_300
    config: ../sim_tum_stereo.yaml
  - name: fr1_rpy_walker
    dataset: ../../out/bench/seq/fr1_rpy_walker
    config: ../tum_fr1.yaml
  - name: bonn_crowd
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
configurations:
  - name: lag4
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.sequential_lag_frames: 4}
  - name: lag4_hold
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.sequential_lag_frames: 4, dynamic.hold_late_points: true}
  - name: lag8
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.sequential_lag_frames: 8}
  - name: lag8_hold
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.sequential_lag_frames: 8, dynamic.hold_late_points: true}
