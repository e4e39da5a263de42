# Fast handheld motion (issue #21) on the real excerpts: fr1/rpy (masking off) and Bonn crowd
# (masked), at stride 1, 2 and 3 (faster motion), from three start frames for the spread, with the
# tracking candidates of the ablation (docs/BENCHMARKS.md, "Fast handheld motion"):
#   .venv/bin/stillpoint bench configs/bench/handheld_excerpts.yaml --out out/bench/handheld_excerpts --jobs 1
name: handheld_excerpts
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
configurations:
  - name: base_s1
  - name: rot_s1
    set: {tracking.motion_rotation_check: true}
  - name: prior_s1
    set: {tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01}
  - name: stamps_prior_s1
    set: {tracking.motion_model_by_stamps: true, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01}
  - name: stamps_prior_rot_s1
    set: {tracking.motion_model_by_stamps: true, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01, tracking.motion_rotation_check: true}
  - name: base_s2
    stride: 2
  - name: rot_s2
    set: {tracking.motion_rotation_check: true}
    stride: 2
  - name: prior_s2
    set: {tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01}
    stride: 2
  - name: stamps_prior_s2
    set: {tracking.motion_model_by_stamps: true, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01}
    stride: 2
  - name: stamps_prior_rot_s2
    set: {tracking.motion_model_by_stamps: true, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01, tracking.motion_rotation_check: true}
    stride: 2
  - name: base_s3
    stride: 3
  - name: rot_s3
    set: {tracking.motion_rotation_check: true}
    stride: 3
  - name: prior_s3
    set: {tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01}
    stride: 3
  - name: stamps_prior_s3
    set: {tracking.motion_model_by_stamps: true, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01}
    stride: 3
  - name: stamps_prior_rot_s3
    set: {tracking.motion_model_by_stamps: true, tracking.motion_prior_rotation_deg: 2, tracking.motion_prior_translation_m: 0.01, tracking.motion_rotation_check: true}
    stride: 3
