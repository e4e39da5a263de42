stillpoint_add_library(system
  SOURCES config.cpp dataset_check.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::io stillpoint::feature stillpoint::dynamic)
