# The commit the binary was built from, refreshed at every build (not only at configure time).
set(STILLPOINT_GENERATED_DIR "${CMAKE_CURRENT_BINARY_DIR}/generated")
add_custom_target(stillpoint_commit_header
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${STILLPOINT_GENERATED_DIR}/stillpoint_commit.h
          -P ${PROJECT_SOURCE_DIR}/cmake/WriteCommit.cmake
  BYPRODUCTS ${STILLPOINT_GENERATED_DIR}/stillpoint_commit.h
  COMMENT "stillpoint_commit.h")

add_executable(stillpoint-slam main.cpp)
add_dependencies(stillpoint-slam stillpoint_commit_header)
target_include_directories(stillpoint-slam PRIVATE ${STILLPOINT_GENERATED_DIR})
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
