# Issue #19: segmentation scheduled where it costs least. dynamic.segment_interval_frames N: the
# async worker starts a frame only N frames after its last start (a keyframe's frame at once), so
# segmentation leaves the two cores to tracking between its runs; the masks in between are carried
# by propagation, older. Paced at 30 Hz (threaded, the deployed async policy: time and ATE) and
# sequential (the lagged stand-in, deterministic: the ATE cost of older masks alone).
# docs/BENCHMARKS.md, "Segmentation every Nth frame":
#   .venv/bin/stillpoint bench configs/bench/segment_interval.yaml --out out/bench/segment_interval --jobs 1
name: segment_interval
repeats: 3
start_frames: [0]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: bonn_crowd_100
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
    reference_correction: bonn
  - name: sim_dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
configurations:
  - name: realtime_every_1
    mode: realtime
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.segment_interval_frames: 1}
  - name: realtime_every_6
    mode: realtime
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.segment_interval_frames: 6}
  - name: realtime_every_10
    mode: realtime
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.segment_interval_frames: 10}
  - name: sequential_every_1
    mode: sequential
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.segment_interval_frames: 1}
  - name: sequential_every_6
    mode: sequential
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.segment_interval_frames: 6}
  - name: sequential_every_10
    mode: sequential
    set: {dynamic.enabled: true, dynamic.policy: async, dynamic.segment_interval_frames: 10}
