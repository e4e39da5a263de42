stillpoint_add_library(mapping
  SOURCES local_mapper.cpp ba_problem.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::feature stillpoint::map stillpoint::optim)
