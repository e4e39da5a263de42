# Issue #19's masked target on the real dynamic excerpt: masking on, async, paced at 30 Hz
# (3 repeats), against the sync masked run (sequential, deterministic) for the ATE ratio.
# docs/BENCHMARKS.md, "Live speed" ("Pose optimisation without Ceres"):
#   .venv/bin/stillpoint bench configs/bench/masked_live.yaml --out out/bench/masked_live --jobs 1
# (STILLPOINT_SLAM=OLD_BINARY for the build before a change).
name: masked_live
repeats: 3
start_frames: [0]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: bonn_crowd_100
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
    reference_correction: bonn
configurations:
  - name: sync_sequential
    mode: sequential
    set: {dynamic.enabled: true, dynamic.policy: sync}
  - name: async_realtime
    mode: realtime
    set: {dynamic.enabled: true, dynamic.policy: async}
