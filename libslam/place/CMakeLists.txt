stillpoint_add_library(place
  SOURCES bow_vector.cpp vocabulary.cpp vocabulary_io.cpp vocabulary_training.cpp
  PUBLIC_DEPS stillpoint::core opencv_core
  PRIVATE_DEPS stillpoint::io Threads::Threads)
