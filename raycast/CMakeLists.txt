add_library(hopnav_raycast STATIC
  src/clearance_grid.cpp
  src/colormap.cpp
  src/image.cpp
  src/render.cpp
  src/scene.cpp)
add_library(hopnav::raycast ALIAS hopnav_raycast)
target_include_directories(hopnav_raycast PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(hopnav_raycast
  PUBLIC hopnav::mesh
  PRIVATE hopnav_warnings embree TBB::tbb fmt::fmt hopnav_stb)
