stillpoint_add_library(system
  SOURCES config.cpp dataset_check.cpp slam_system.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::io stillpoint::feature stillpoint::dynamic
              stillpoint::map stillpoint::optim stillpoint::tracking stillpoint::mapping)

