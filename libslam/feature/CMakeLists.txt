stillpoint_add_library(feature
  SOURCES orb_options.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera opencv_core)
