# Dynamic masking in threaded runs paced like a live 30 Hz camera (--realtime): the async policy
# as deployed (segmentation in its own thread, tracking never waits), against no masking.
#   .venv/bin/stillpoint bench configs/bench/masking_realtime.yaml --out out/bench/masking_realtime --jobs 1
name: masking_realtime
repeats: 3
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: sim_dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: sim_dynamic_stereo
    dataset: ../../out/bench/seq/sim_dynamic_stereo_300
    config: ../sim_tum_stereo.yaml
  - name: fr1_rpy_walker
    dataset: ../../out/bench/seq/fr1_rpy_walker
    config: ../tum_fr1.yaml
  - name: bonn_crowd
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
configurations:
  - name: "off_realtime"
    mode: realtime
    set: {dynamic.enabled: false}
  - name: async_realtime
    mode: realtime
    set: {dynamic.enabled: true, dynamic.policy: async}
