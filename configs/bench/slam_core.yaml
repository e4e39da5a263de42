# SLAM core without masking: simulated and real sequences, deterministic (--sequential), each
# from three start frames for the spread. docs/BENCHMARKS.md, "SLAM core", has the generation
# commands (the sequences of "Dynamic masking" plus the 150-frame ones) and the results:
#   .venv/bin/stillpoint bench configs/bench/slam_core.yaml --out out/bench/slam_core --jobs 2
name: slam_core
repeats: 1
start_frames: [0, 10, 20]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: sim_ideal_rgbd_150
    dataset: ../../out/bench/seq/sim_ideal_tum_150
    config: ../sim_tum_rgbd.yaml
  - name: sim_ideal_stereo_150
    dataset: ../../out/bench/seq/sim_ideal_stereo_150
    config: ../sim_tum_stereo.yaml
  - name: sim_ideal_rgbd_300
    dataset: ../../out/bench/seq/sim_ideal_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: sim_dynamic_rgbd_300
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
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
configurations:
  - name: unmasked
    set: {dynamic.enabled: false}
