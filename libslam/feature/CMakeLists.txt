stillpoint_add_library(feature
  SOURCES orb_options.cpp exclusion_mask.cpp orb_extractor.cpp matcher.cpp measurements.cpp stereo_matcher.cpp
          grey_image.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_features2d)
