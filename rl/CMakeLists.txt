add_library(hopnav_rl STATIC
  src/hop_dataset.cpp)
add_library(hopnav::rl ALIAS hopnav_rl)
target_include_directories(hopnav_rl PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(hopnav_rl
  PUBLIC hopnav::surface_features hopnav::dynamics hopnav::mesh
  PRIVATE hopnav_warnings TBB::tbb)
