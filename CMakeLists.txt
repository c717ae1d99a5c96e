cmake_minimum_required(VERSION 3.25)
project(evlink VERSION 0.1.0 DESCRIPTION "Optical communication testbed for event cameras" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EVLINK_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(EVLINK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EVLINK_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(EVLINK_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
set(EVLINK_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined or thread")
set(EVLINK_WITH_METAVISION "AUTO" CACHE STRING "Live EVK4 source via OpenEB's MetavisionHAL: AUTO, ON or OFF")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(EvlinkHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 COMPONENTS C)

# A fuzz build instruments every evlink library for coverage, ASan and UBSan; the fuzz targets
# themselves add the libFuzzer main (tests/fuzz).
if(EVLINK_BUILD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(estimator)
foreach(dir render sim apps)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

if(EVLINK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EVLINK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
