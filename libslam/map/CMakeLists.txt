stillpoint_add_library(map
  SOURCES map.cpp projection.cpp map_file.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::feature stillpoint::place opencv_core
  PRIVATE_DEPS stillpoint::io)
