stillpoint_add_library(map
  SOURCES map.cpp projection.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::feature opencv_core)
