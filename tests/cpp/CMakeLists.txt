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
stillpoint_add_test(io feature_log_test SOURCES io/feature_log_test.cpp
  DEPS stillpoint::io stillpoint_test_support nlohmann_json::nlohmann_json)
stillpoint_add_test(io frame_stream_test SOURCES io/frame_stream_test.cpp
  DEPS stillpoint::io stillpoint_test_support nlohmann_json::nlohmann_json)
stillpoint_add_test(system config_test SOURCES system/config_test.cpp
  DEPS stillpoint::system stillpoint_test_support opencv_imgcodecs)

stillpoint_add_test(feature orb_test SOURCES feature/orb_test.cpp DEPS stillpoint::feature stillpoint_test_support opencv_imgproc)
stillpoint_add_test(feature matching_test SOURCES feature/matching_test.cpp
  DEPS stillpoint::feature stillpoint_test_support opencv_imgproc opencv_calib3d opencv_imgcodecs)

if(STILLPOINT_BUILD_BENCHMARKS)
  add_executable(bench_feature bench/feature_bench.cpp)
  target_link_libraries(bench_feature PRIVATE stillpoint::feature stillpoint::system benchmark::benchmark
    opencv_features2d opencv_imgcodecs opencv_imgproc opencv_calib3d)
  target_compile_definitions(bench_feature PRIVATE STILLPOINT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    STILLPOINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(bench_feature PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  stillpoint_apply_defaults(bench_feature)

  add_executable(bench_place bench/place_bench.cpp)
  target_link_libraries(bench_place PRIVATE stillpoint::place benchmark::benchmark)
  set_target_properties(bench_place PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  stillpoint_apply_defaults(bench_place)

  add_executable(bench_optim bench/optim_bench.cpp)
  target_link_libraries(bench_optim PRIVATE stillpoint::optim stillpoint_test_support benchmark::benchmark)
  set_target_properties(bench_optim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  stillpoint_apply_defaults(bench_optim)
endif()

stillpoint_add_test(optim optim_test SOURCES optim/optim_test.cpp DEPS stillpoint::optim stillpoint_test_support)
stillpoint_add_test(map map_test SOURCES map/map_test.cpp DEPS stillpoint::map)
stillpoint_add_test(map map_file_test SOURCES map/map_file_test.cpp DEPS stillpoint::map stillpoint_test_support)
stillpoint_add_test(place vocabulary_test SOURCES place/vocabulary_test.cpp DEPS stillpoint::place stillpoint_test_support)
stillpoint_add_test(place keyframe_database_test SOURCES place/keyframe_database_test.cpp DEPS stillpoint::place)
stillpoint_add_test(mapping mapping_test SOURCES mapping/mapping_test.cpp DEPS stillpoint::mapping stillpoint::tracking
  stillpoint_test_support)
stillpoint_add_test(tracking tracker_test SOURCES tracking/tracker_test.cpp DEPS stillpoint::tracking stillpoint_test_support)
stillpoint_add_test(dynamic masker_test SOURCES dynamic/masker_test.cpp
  DEPS stillpoint::dynamic stillpoint_test_support opencv_imgcodecs)
stillpoint_add_test(dynamic async_test SOURCES dynamic/async_test.cpp
  DEPS stillpoint::dynamic stillpoint_test_support opencv_imgproc)
stillpoint_add_test(dynamic motion_check_test SOURCES dynamic/motion_check_test.cpp
  DEPS stillpoint::dynamic opencv_imgproc)
stillpoint_add_test(dynamic mover_check_test SOURCES dynamic/mover_check_test.cpp
  DEPS stillpoint::dynamic opencv_imgproc)
stillpoint_add_test(loop loop_test SOURCES loop/loop_test.cpp DEPS stillpoint::loop stillpoint_test_support)
stillpoint_add_test(loop loop_closing_test SOURCES loop/loop_closing_test.cpp DEPS stillpoint::loop stillpoint_test_support)
stillpoint_add_test(loop loop_detector_test SOURCES loop/loop_detector_test.cpp DEPS stillpoint::loop stillpoint_test_support)
