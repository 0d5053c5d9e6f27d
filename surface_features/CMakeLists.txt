add_library(hopnav_surface_features STATIC
  src/geodesics.cpp
  src/spectral.cpp
  src/surface_fields.cpp)
add_library(hopnav::surface_features ALIAS hopnav_surface_features)
target_include_directories(hopnav_surface_features PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(hopnav_surface_features
  PUBLIC hopnav::dynamics hopnav::raycast hopnav::mesh
  PRIVATE hopnav_warnings hopnav_mesh_cgal Spectra::Spectra TBB::tbb)
