stillpoint_add_library(dynamic
  SOURCES coco_classes.cpp dynamic_options.cpp mask_source.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::feature
  PRIVATE_DEPS opencv_imgcodecs)
