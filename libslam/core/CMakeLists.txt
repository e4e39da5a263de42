stillpoint_add_library(core
  SOURCES issues.cpp options.cpp strings.cpp timestamp.cpp se3.cpp
  PUBLIC_DEPS Eigen3::Eigen)
