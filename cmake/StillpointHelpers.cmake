# Helpers shared by every target of the project.
#
# stillpoint_add_library(<module> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
#   Adds the static library `stillpoint_<module>` (alias `stillpoint::<module>`) built from
#   libslam/<module>/. Headers are included as "<module>/file.h" from libslam/. A module may only
#   use what it lists: a dependency pointing the wrong way (e.g. camera -> io) does not compile,
#   because the other module's headers and symbols are not reachable.
#
# stillpoint_add_test(<module> <name> SOURCES ... [DEPS ...])
#   Adds the GoogleTest program `test_<module>_<name>` and registers its cases with ctest under
#   names `<module>/<name>.<Suite>.<Case>`, so `ctest -R camera/` runs the camera tests.

set(STILLPOINT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
set(STILLPOINT_SOURCE_ROOT ${PROJECT_SOURCE_DIR}/libslam)

function(stillpoint_apply_defaults target)
  target_compile_options(${target} PRIVATE ${STILLPOINT_WARNINGS})
  if(STILLPOINT_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
endfunction()

function(stillpoint_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target stillpoint_${module})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(stillpoint::${module} ALIAS ${target})
  # Only this module's own folder is visible through its include root; other modules' headers
  # arrive through their targets' usage requirements.
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include/${module}_root>)
  file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/include/${module}_root)
  file(CREATE_LINK ${STILLPOINT_SOURCE_ROOT}/${module}
       ${PROJECT_BINARY_DIR}/include/${module}_root/${module} SYMBOLIC)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  stillpoint_apply_defaults(${target})
endfunction()

function(stillpoint_add_test module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  set(target test_${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    STILLPOINT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    STILLPOINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  stillpoint_apply_defaults(${target})
  include(GoogleTest)
  gtest_discover_tests(${target} TEST_PREFIX "${module}/${name}." DISCOVERY_TIMEOUT 60)
endfunction()
