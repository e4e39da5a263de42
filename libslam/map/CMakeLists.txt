stillpoint_add_library(map
  SOURCES map.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::feature opencv_core)
