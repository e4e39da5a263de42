# Stillpoint: visual SLAM that keeps its map on the still world.
# Plain CMake over Debian 12 packages. Each libslam/ module is one target; see cmake/StillpointHelpers.cmake.
cmake_minimum_required(VERSION 3.22)
project(stillpoint VERSION 0.1.0 LANGUAGES CXX)

option(STILLPOINT_BUILD_TESTS "Build the GoogleTest suites under tests/cpp" ON)
option(STILLPOINT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(STILLPOINT_NATIVE "Compile for this machine's CPU (-march=native); binaries then may not run elsewhere" OFF)
set(STILLPOINT_SANITIZE "" CACHE STRING "Build everything with a sanitizer: thread or address (empty: none)")
set_property(CACHE STILLPOINT_SANITIZE PROPERTY STRINGS "" thread address)
if(STILLPOINT_SANITIZE STREQUAL "thread" OR STILLPOINT_SANITIZE STREQUAL "address")
  # Applied to every target (libraries, executables, tests), compile and link alike.
  add_compile_options(-fsanitize=${STILLPOINT_SANITIZE} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${STILLPOINT_SANITIZE})
elseif(NOT STILLPOINT_SANITIZE STREQUAL "")
  message(FATAL_ERROR "STILLPOINT_SANITIZE is '${STILLPOINT_SANITIZE}'; expected thread, address or empty")
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

find_package(OpenCV 4.5 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d dnn video)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.0 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

include(cmake/StillpointHelpers.cmake)

if(STILLPOINT_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()
if(STILLPOINT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(libslam)
add_subdirectory(app)
if(STILLPOINT_BUILD_TESTS)
  add_subdirectory(tests/cpp)
endif()
