# Dynamic masking: off / sync / async, deterministic (--sequential; async with the lag of the
# measured segmentation time). docs/BENCHMARKS.md, "Dynamic masking", has the sequences'
# generation commands and the results:
#   .venv/bin/stillpoint bench configs/bench/masking.yaml --out out/bench/masking
name: masking
repeats: 1
start_frames: [0, 15]      # two stretches of every sequence: the spread a default must beat
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: sim_ideal_rgbd
    dataset: ../../out/bench/seq/sim_ideal_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: sim_dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: sim_ideal_stereo
    dataset: ../../out/bench/seq/sim_ideal_stereo_300
    config: ../sim_tum_stereo.yaml
  - name: sim_dynamic_stereo
    dataset: ../../out/bench/seq/sim_dynamic_stereo_300
    config: ../sim_tum_stereo.yaml
  - name: fr1_rpy_clean
    dataset: ../../../shared/datasets/tum_fr1_rpy_first100
    config: ../tum_fr1.yaml
  - name: fr1_rpy_walker
    dataset: ../../out/bench/seq/fr1_rpy_walker
    config: ../tum_fr1.yaml
  - name: bonn_crowd
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
  - name: bonn_crowd_corrected
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
    reference_correction: bonn
configurations:
  - name: "off"
    set: {dynamic.enabled: false}
  - name: sync
    set: {dynamic.enabled: true}
  - name: async
    set: {dynamic.enabled: true, dynamic.policy: async}
