# Live speed, masking off, paced at 30 Hz (--realtime), with the per-frame instrumentation
# (tracking steps, lock waits, CPU time; docs/formats.md). docs/BENCHMARKS.md, "Live speed":
#   .venv/bin/stillpoint sim --scenario ideal --frames 3000 --out out/bench/seq/sim_ideal_3000
#   .venv/bin/stillpoint bench configs/bench/live_speed.yaml --out out/bench/live_speed --jobs 1
#   .venv/bin/stillpoint timing out/bench/live_speed/runs/sim_ideal_3000/realtime-unmasked/00 --windows 500
# One run at a time (--jobs 1): the runs are the load being measured.
name: live_speed
repeats: 2
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: fr1_rpy_100
    dataset: ../../../shared/datasets/tum_fr1_rpy_first100
    config: ../tum_fr1.yaml
  - name: bonn_crowd_100
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
    reference_correction: bonn
  - name: sim_ideal_3000
    dataset: ../../out/bench/seq/sim_ideal_3000
    config: ../sim_rgbd.yaml
configurations:
  - name: realtime-unmasked
    mode: realtime
    set: {dynamic.enabled: false}
