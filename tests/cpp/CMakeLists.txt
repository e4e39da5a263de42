# One folder per libslam module; ctest names are <module>/<program>.<Suite>.<Case>.
add_library(stillpoint_test_support INTERFACE)
target_include_directories(stillpoint_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

stillpoint_add_test(core core_test SOURCES core/core_test.cpp DEPS stillpoint::core)
stillpoint_add_test(camera camera_test SOURCES camera/camera_test.cpp
  DEPS stillpoint::camera opencv_calib3d opencv_imgproc)
stillpoint_add_test(io yaml_options_test SOURCES io/yaml_options_test.cpp
  DEPS stillpoint::io stillpoint_test_support)
stillpoint_add_test(io dataset_test SOURCES io/dataset_test.cpp
  DEPS stillpoint::io stillpoint_test_support opencv_imgcodecs)
stillpoint_add_test(io trajectory_test SOURCES io/trajectory_test.cpp
  DEPS stillpoint::io stillpoint_test_support)
stillpoint_add_test(system config_test SOURCES system/config_test.cpp
  DEPS stillpoint::system stillpoint_test_support opencv_imgcodecs)
