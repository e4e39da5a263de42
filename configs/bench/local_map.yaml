# Local-map size cap (tracking.local_map_keyframes, issue #19): accuracy and tracking time with no
# cap and with caps, sequential (deterministic), each sequence from three start frames for the
# spread. docs/BENCHMARKS.md, "Live speed", has the generation commands and the results:
#   .venv/bin/stillpoint bench configs/bench/local_map.yaml --out out/bench/local_map --jobs 2
name: local_map
repeats: 1
start_frames: [0, 10, 20]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: sim_ideal_rgbd_300
    dataset: ../../out/bench/seq/sim_ideal_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: sim_ideal_stereo_300
    dataset: ../../out/bench/seq/sim_ideal_stereo_300
    config: ../sim_tum_stereo.yaml
  - name: sim_dynamic_rgbd_300
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: sim_ideal_rgbd_700_s5
    dataset: ../../out/bench/seq/sim_ideal_tum_700_s5
    config: ../sim_tum_rgbd.yaml
  - name: fr1_rpy_100
    dataset: ../../../shared/datasets/tum_fr1_rpy_first100
    config: ../tum_fr1.yaml
  - name: euroc_v101_micro
    dataset: ../../../shared/datasets/euroc_V1_01_easy_micro
    config: ../euroc.yaml
    groundtruth: ../../../shared/datasets/euroc_V1_01_easy_micro/gt/V101_gt_tum_evo.txt
  - name: bonn_crowd_100
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
  - name: sim_ideal_3000
    dataset: ../../out/bench/seq/sim_ideal_3000
    config: ../sim_rgbd.yaml
configurations:
  - name: no-cap
    set: {dynamic.enabled: false, tracking.local_map_keyframes: 0}
  - name: cap40
    set: {dynamic.enabled: false, tracking.local_map_keyframes: 40}
  - name: cap20
    set: {dynamic.enabled: false, tracking.local_map_keyframes: 20}
