# What the default vocabulary (stillpoint_k10L4.spvoc beside this file) is trained on; paths are
# relative to this file. tools/train_vocabulary.sh generates the simulated sequences into
# .cache/vocabulary/ (fixed seeds) and runs:
#   build/bin/stillpoint-vocab train --sources configs/vocabulary/default_sources.yaml --k 10 --levels 4 --seed 1 \
#     --out configs/vocabulary/stillpoint_k10L4.spvoc
# Real frames come from ../shared/datasets (the three excerpts), people masked where they walk.
sources:
  # generated: the simulator's room, three scenarios, two cameras
  - {dataset: ../../.cache/vocabulary/ideal_tum_600, config: ../sim_tum_rgbd.yaml, set: {dynamic.enabled: false}, every: 3}
  - {dataset: ../../.cache/vocabulary/low_light_300, config: ../sim_rgbd.yaml, set: {dynamic.enabled: false}, every: 3}
  - dataset: ../../.cache/vocabulary/dynamic_tum_300
    config: ../sim_tum_rgbd.yaml
    set: {dynamic.enabled: true, dynamic.source: folder, dynamic.mask_folder: ../../.cache/vocabulary/dynamic_tum_300/mask}
    every: 3
  # real: TUM fr1/rpy, EuRoC V1_01 (raw stereo, rectified as a run does), Bonn crowd with YOLO masks
  - {dataset: ../../../shared/datasets/tum_fr1_rpy_first100, config: ../tum_fr1.yaml, set: {dynamic.enabled: false}, every: 2}
  - {dataset: ../../../shared/datasets/euroc_V1_01_easy_micro, config: ../euroc.yaml, set: {dynamic.enabled: false}, every: 2}
  - {dataset: ../../../shared/datasets/bonn_crowd_busy100, config: ../bonn.yaml, every: 2}
