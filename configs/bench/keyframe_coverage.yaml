# Keyframes in turns on the spot (issue #21; docs/BENCHMARKS.md "Turns on the spot"): the counting
# rule of main against a keyframe also when the tracked points cover less than 60 % of the image's
# cells with features (tracking.keyframe_min_coverage), from three start frames for the spread.
# Sequences: `stillpoint sim --scenario S --camera tum --frames 300 --out out/bench/seq/sim_S_tum_300`
# for S = ideal, dynamic, pushed_object (pushed_object: the people masked with the simulator's masks).
#   .venv/bin/stillpoint bench configs/bench/keyframe_coverage.yaml --out out/bench/keyframe_coverage --jobs 1
name: keyframe_coverage
repeats: 1
start_frames: [0, 10, 20]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: ideal_rgbd
    dataset: ../../out/bench/seq/sim_ideal_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: pushed_object_people
    dataset: ../../out/bench/seq/sim_pushed_object_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.source: folder, dynamic.mask_folder: ../../out/bench/seq/sim_pushed_object_tum_300/mask}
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
  - name: base
  - name: coverage_0.6
    set: {tracking.keyframe_min_coverage: 0.6}
