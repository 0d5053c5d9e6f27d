hopnav_add_module(core
  SOURCES
    src/file_io.cpp
    src/hdf5_file.cpp
    src/limits.cpp
  PUBLIC Eigen3::Eigen
  PRIVATE hopnav_hdf5)
# version.hpp is generated from the project version, beside the module's own headers.
target_include_directories(hopnav_core PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated/include>)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in
  ${PROJECT_BINARY_DIR}/generated/include/hopnav/core/version.hpp @ONLY)
