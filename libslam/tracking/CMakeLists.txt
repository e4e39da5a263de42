stillpoint_add_library(tracking
  SOURCES tracker.cpp pose_search.cpp relocaliser.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::feature stillpoint::map stillpoint::place stillpoint::optim
  PRIVATE_DEPS opencv_calib3d)
