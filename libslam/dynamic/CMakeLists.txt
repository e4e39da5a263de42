stillpoint_add_library(dynamic
  SOURCES coco_classes.cpp dynamic_options.cpp mask_source.cpp yolo_masker.cpp segmentation_scheduler.cpp
          mask_propagator.cpp dynamic_masker.cpp pose_history.cpp motion_check.cpp mover_check.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::feature opencv_dnn
  PRIVATE_DEPS opencv_imgcodecs opencv_imgproc opencv_dnn opencv_video opencv_calib3d Threads::Threads)
