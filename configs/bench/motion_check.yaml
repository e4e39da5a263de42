# The instance motion check (dynamic.motion_check) on static_people, RGB-D, three noise seeds,
# exact per-instance masks from the simulator (the folder source), deterministic (--sequential).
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
configurations:
  - name: unmasked
    set: {dynamic.enabled: false}
  - name: masked
    set: {dynamic.enabled: true, dynamic.source: folder}
  - name: checked
    set: {dynamic.enabled: true, dynamic.source: folder, dynamic.motion_check: instances}
  - name: checked_short
    set: {dynamic.enabled: true, dynamic.source: folder, dynamic.motion_check: instances, dynamic.check.static_baseline_frames: 5}
