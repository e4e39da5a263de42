# Every simulated scenario, RGB-D and stereo, 300 frames on the same route, unmasked,
# deterministic (--sequential), from three start frames for the spread. docs/BENCHMARKS.md,
# "SLAM core" > "Every scenario", has the generation commands and the results:
#   .venv/bin/stillpoint bench configs/bench/scenarios.yaml --out out/bench/scenarios --jobs 1
name: scenarios
repeats: 1
start_frames: [0, 10, 20]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: ideal_rgbd
    dataset: ../../out/bench/seq/sim_ideal_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: ideal_stereo
    dataset: ../../out/bench/seq/sim_ideal_stereo_300
    config: ../sim_tum_stereo.yaml
  - name: low_light_rgbd
    dataset: ../../out/bench/seq/sim_low_light_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: low_light_stereo
    dataset: ../../out/bench/seq/sim_low_light_stereo_300
    config: ../sim_tum_stereo.yaml
  - name: low_texture_rgbd
    dataset: ../../out/bench/seq/sim_low_texture_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: low_texture_stereo
    dataset: ../../out/bench/seq/sim_low_texture_stereo_300
    config: ../sim_tum_stereo.yaml
  - name: dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: dynamic_stereo
    dataset: ../../out/bench/seq/sim_dynamic_stereo_300
    config: ../sim_tum_stereo.yaml
configurations:
  - name: unmasked
    set: {dynamic.enabled: false}
