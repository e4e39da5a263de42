# The first pose estimate's inlier gate (tracking.min_initial_inliers; issues #13 and #21): the
# motion model's (or reference keyframe's) pose goes on to the local-map search with this many
# inliers (0: min_motion_matches = 20, the behaviour before the option; ORB-SLAM: 10). Real
# excerpts at stride 1, 2 and 3, three start frames (docs/BENCHMARKS.md, "The first pose
# estimate's inlier gate"):
#   .venv/bin/stillpoint bench configs/bench/initial_inliers.yaml --out out/bench/initial_inliers --jobs 1
name: initial_inliers
repeats: 1
start_frames: [0, 10, 20]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: fr1_rpy_100
    dataset: ../../../shared/datasets/tum_fr1_rpy_first100
    config: ../tum_fr1.yaml
    set: {dynamic.enabled: false}
  - name: bonn_crowd_100
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
    reference_correction: bonn
  - name: sim_ideal_rgbd_300
    dataset: ../../out/bench/seq/sim_ideal_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.enabled: false}
  - name: sim_dynamic_rgbd_300
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
configurations:
  - name: gate20_s1
  - name: gate15_s1
    set: {tracking.min_initial_inliers: 15}
  - name: gate10_s1
    set: {tracking.min_initial_inliers: 10}
  - name: gate20_s2
    stride: 2
  - name: gate15_s2
    set: {tracking.min_initial_inliers: 15}
    stride: 2
  - name: gate10_s2
    set: {tracking.min_initial_inliers: 10}
    stride: 2
  - name: gate20_s3
    stride: 3
  - name: gate15_s3
    set: {tracking.min_initial_inliers: 15}
    stride: 3
  - name: gate10_s3
    set: {tracking.min_initial_inliers: 10}
    stride: 3
