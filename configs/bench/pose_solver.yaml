# Tracking's pose optimisation: the dense solver (optim/pose_optimizer.cpp) against the Ceres solve
# it replaced, on every kind of sequence, from three start frames (the spread). Run once per
# build, with STILLPOINT_SLAM naming the build before the change for the "before" pass
# (docs/BENCHMARKS.md, "Live speed": "Pose optimisation without Ceres" has the commands):
#   .venv/bin/stillpoint bench configs/bench/pose_solver.yaml --out out/bench/pose_solver_new --jobs 1
# Sequences: `stillpoint sim --scenario S --camera tum --frames 300 --out out/bench/seq/sim_S_tum_300`
# (S = ideal, dynamic, pushed_object), static_people seed 0 (docs/BENCHMARKS.md "Motion check").
name: pose_solver
repeats: 1
start_frames: [0, 10, 20]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: ideal_rgbd
    dataset: ../../out/bench/seq/sim_ideal_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.enabled: false}
  - name: dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: pushed_object_people
    dataset: ../../out/bench/seq/sim_pushed_object_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.source: folder, dynamic.mask_folder: ../../out/bench/seq/sim_pushed_object_tum_300/mask}
  - name: static_people_s0
    dataset: ../../out/bench/seq/sim_static_people_s0_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.source: folder, dynamic.mask_folder: ../../out/bench/seq/sim_static_people_s0_tum_300/mask}
  - name: fr1_rpy_100
    dataset: ../../../shared/datasets/tum_fr1_rpy_first100
    config: ../tum_fr1.yaml
    set: {dynamic.enabled: false}
  - name: bonn_crowd_100
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
    reference_correction: bonn
  - name: euroc_v101_micro
    dataset: ../../../shared/datasets/euroc_V1_01_easy_micro
    config: ../euroc.yaml
    groundtruth: ../../../shared/datasets/euroc_V1_01_easy_micro/gt/V101_gt_tum_evo.txt
configurations:
  - name: sequential
