add_executable(stillpoint-slam main.cpp)
target_link_libraries(stillpoint-slam PRIVATE stillpoint::system CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(stillpoint-slam PRIVATE STILLPOINT_VERSION="${PROJECT_VERSION}")
stillpoint_apply_defaults(stillpoint-slam)

add_executable(stillpoint-segment segment_main.cpp)
target_link_libraries(stillpoint-segment PRIVATE stillpoint::system CLI11::CLI11 spdlog::spdlog)
stillpoint_apply_defaults(stillpoint-segment)

add_executable(stillpoint-vocab vocab_main.cpp)
target_link_libraries(stillpoint-vocab PRIVATE stillpoint::system stillpoint::place CLI11::CLI11 spdlog::spdlog
  nlohmann_json::nlohmann_json)
stillpoint_apply_defaults(stillpoint-vocab)
