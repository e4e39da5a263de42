stillpoint_add_library(io
  SOURCES yaml_options.cpp dataset_options.cpp dataset_index.cpp text_table.cpp frame_source.cpp
          trajectory.cpp run_record.cpp frame_view.cpp feature_log.cpp frame_stream.cpp
  PUBLIC_DEPS stillpoint::core stillpoint::camera yaml-cpp opencv_core
  PRIVATE_DEPS opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json spdlog::spdlog)
