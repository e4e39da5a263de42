stillpoint_add_library(tracking
  SOURCES tracker.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::feature stillpoint::map stillpoint::optim)
