stillpoint_add_library(dynamic
  SOURCES coco_classes.cpp dynamic_options.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::feature)
