cmake_minimum_required(VERSION 3.22)  # gtest_discover_tests(TEST_FILTER)
# C is enabled because VTK (pulled in by PCL) needs MPI::MPI_C.
project(hopnav VERSION 0.17.0 LANGUAGES C CXX
  DESCRIPTION "Planning for hopping rovers on small bodies")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

option(HOPNAV_WERROR "Treat compiler warnings as errors" OFF)
option(HOPNAV_BUILD_TESTS "Build the GoogleTest suites" ON)
option(HOPNAV_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(HOPNAV_FUZZ "Build only the libraries, instrumented, and the libFuzzer targets of every reader (clang)" OFF)
set(HOPNAV_SHAPES_DIR "${PROJECT_SOURCE_DIR}/../shared/shapes" CACHE PATH
  "Folder with the real shape models used by tests and benchmarks")

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(HopnavWarnings)
include(HopnavModule)

if(HOPNAV_FUZZ)
  # The fuzz build (tests/fuzz/CMakeLists.txt): the readers' sources compiled again with the
  # fuzzer's instrumentation, linked with the libraries of the normal build.
  set(HOPNAV_BUILD_TESTS OFF)
  set(HOPNAV_BUILD_BENCHMARKS OFF)
  include(HopnavDependencies)
  add_subdirectory(tests/fuzz)
  return()
endif()

include(HopnavDependencies)

add_subdirectory(core)
add_subdirectory(mesh)
add_subdirectory(raycast)
add_subdirectory(viz)
add_subdirectory(dynamics)
add_subdirectory(surface_features)
add_subdirectory(rl)
add_subdirectory(apps)
if(HOPNAV_PYTHON)
  add_subdirectory(python)
endif()
include(HopnavInstall)

if(HOPNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HOPNAV_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
