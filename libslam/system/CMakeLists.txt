stillpoint_add_library(system
  SOURCES config.cpp dataset_check.cpp run_geometry.cpp frame_preparation.cpp tracking_stage.cpp mapping_stage.cpp loop_stage.cpp
          stage_runners.cpp run_outputs.cpp slam_system.cpp segment_run.cpp vocabulary_data.cpp
          place_retrieval.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera stillpoint::io stillpoint::feature stillpoint::dynamic
              stillpoint::map stillpoint::place stillpoint::optim stillpoint::tracking stillpoint::mapping stillpoint::loop)

target_link_libraries(stillpoint_system PRIVATE opencv_imgcodecs spdlog::spdlog nlohmann_json::nlohmann_json)
