# The instance motion check (dynamic.motion_check) on static_people, RGB-D, three noise seeds, and
# on the same scene without the sway (still_people), exact per-instance masks from the simulator
# (the folder source), deterministic (--sequential).
# docs/BENCHMARKS.md, "Motion check", has the generation commands and the results:
#   .venv/bin/stillpoint bench configs/bench/motion_check.yaml --out out/bench/motion_check --jobs 1
name: motion_check
repeats: 1
start_frames: [0]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: static_people_s0
    dataset: ../../out/bench/seq/sim_static_people_s0_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.mask_folder: ../../out/bench/seq/sim_static_people_s0_tum_300/mask}
  - name: static_people_s1
    dataset: ../../out/bench/seq/sim_static_people_s1_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.mask_folder: ../../out/bench/seq/sim_static_people_s1_tum_300/mask}
  - name: static_people_s2
    dataset: ../../out/bench/seq/sim_static_people_s2_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.mask_folder: ../../out/bench/seq/sim_static_people_s2_tum_300/mask}
  - name: still_people_s0
    dataset: ../../out/bench/seq/sim_still_people_s0_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.mask_folder: ../../out/bench/seq/sim_still_people_s0_tum_300/mask}
configurations:
  - name: unmasked
    set: {dynamic.enabled: false}
  - name: masked
    set: {dynamic.enabled: true, dynamic.source: folder}
  - name: checked
    set: {dynamic.enabled: true, dynamic.source: folder, dynamic.motion_check: instances}
  - name: checked_short
    set: {dynamic.enabled: true, dynamic.source: folder, dynamic.motion_check: instances, dynamic.check.static_baseline_frames: 5}
  # The part with people in view (the route's last corner, frames 250-299, has none and dominates
  # the whole-route RMSE: it moves by 5-10 mm between any two configurations).
  - name: unmasked_250
    set: {dynamic.enabled: false}
    args: [--max-frames, "250"]
  - name: masked_250
    set: {dynamic.enabled: true, dynamic.source: folder}
    args: [--max-frames, "250"]
  - name: checked_250
    set: {dynamic.enabled: true, dynamic.source: folder, dynamic.motion_check: instances}
    args: [--max-frames, "250"]
