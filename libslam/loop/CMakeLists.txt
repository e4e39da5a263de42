stillpoint_add_library(loop
  SOURCES loop_options.cpp similarity.cpp pose_graph.cpp loop_detector.cpp loop_closer.cpp global_ba.cpp
          map_merger.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::feature stillpoint::map stillpoint::place
              stillpoint::optim stillpoint::tracking stillpoint::mapping)
