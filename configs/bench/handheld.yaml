# Fast handheld motion (issue #21): the simulated `handheld` scenario, 1000 frames, three motion
# seeds, RGB-D and stereo, beside the driven `ideal` route with the same camera; no loop closing
# (tracking + local BA only, as ORB-SLAM3's figures on fr1/rpy), masking off (a static room).
# docs/BENCHMARKS.md, "Fast handheld motion", has the generation commands and the results:
#   .venv/bin/stillpoint bench configs/bench/handheld.yaml --out out/bench/handheld --jobs 1
# Sequential (deterministic). handheld_sharp_s0: seed 0 without motion blur (--exposure-ms 0).
name: handheld
repeats: 1
start_frames: [0]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: handheld_s0
    dataset: ../../out/bench/seq/sim_handheld_kinect_1000_s0
    config: ../sim_kinect_rgbd.yaml
  - name: handheld_s1
    dataset: ../../out/bench/seq/sim_handheld_kinect_1000_s1
    config: ../sim_kinect_rgbd.yaml
  - name: handheld_s2
    dataset: ../../out/bench/seq/sim_handheld_kinect_1000_s2
    config: ../sim_kinect_rgbd.yaml
  - name: ideal
    dataset: ../../out/bench/seq/sim_ideal_kinect_1000
    config: ../sim_kinect_rgbd.yaml
  - name: handheld_sharp_s0
    dataset: ../../out/bench/seq/sim_handheld_sharp_kinect_1000_s0
    config: ../sim_kinect_rgbd.yaml
  - name: handheld_stereo_s0
    dataset: ../../out/bench/seq/sim_handheld_kinect_stereo_1000_s0
    config: ../sim_kinect_stereo.yaml
configurations:
  - name: base
    set: {dynamic.enabled: false, loop.enabled: false}
  - name: rot
    set: {dynamic.enabled: false, loop.enabled: false, tracking.motion_rotation_check: true}
  - name: prior
    set: {dynamic.enabled: false, loop.enabled: false, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01}
  - name: stamps_prior
    set: {dynamic.enabled: false, loop.enabled: false, tracking.motion_model_by_stamps: true, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01}
  - name: stamps_prior_rot
    set: {dynamic.enabled: false, loop.enabled: false, tracking.motion_model_by_stamps: true, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01, tracking.motion_rotation_check: true}
  - name: close3.2
    set: {dynamic.enabled: false, loop.enabled: false, tracking.rgbd_close_depth: 3.2}
