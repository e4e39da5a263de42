# Mask dilation with the default model (YOLO11n-seg 320, sync, --sequential) on two start frames
# per sequence, so a default is chosen only from a difference larger than the spread.
#   .venv/bin/stillpoint bench configs/bench/masking_dilation.yaml --out out/bench/masking_dilation
name: masking_dilation
repeats: 1
start_frames: [0, 15]
eval: {max_diff: 0.02, align: se3}
sequences:
  - name: sim_dynamic_rgbd
    dataset: ../../out/bench/seq/sim_dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
  - name: fr1_rpy_walker
    dataset: ../../out/bench/seq/fr1_rpy_walker
    config: ../tum_fr1.yaml
  - name: bonn_crowd
    dataset: ../../../shared/datasets/bonn_crowd_busy100
    config: ../bonn.yaml
configurations:
  - name: dilate0
    set: {dynamic.dilation_px: 0}
  - name: dilate2
    set: {dynamic.dilation_px: 2}
  - name: dilate5
    set: {dynamic.dilation_px: 5}
  - name: dilate10
    set: {dynamic.dilation_px: 10}
