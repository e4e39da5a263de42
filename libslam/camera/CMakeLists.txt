stillpoint_add_library(camera
  SOURCES camera_options.cpp pinhole.cpp depth_model.cpp stereo_rig.cpp
  PUBLIC_DEPS stillpoint::core opencv_core
  PRIVATE_DEPS opencv_calib3d opencv_imgproc)
