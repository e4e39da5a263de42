stillpoint_add_library(place
  SOURCES bow_vector.cpp vocabulary.cpp vocabulary_io.cpp vocabulary_training.cpp keyframe_database.cpp bow_matcher.cpp
          place_options.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::feature opencv_core
  PRIVATE_DEPS stillpoint::io Threads::Threads)
