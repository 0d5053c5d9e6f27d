add_library(hopnav_surface_features STATIC
  src/body_file.cpp
  src/feature_map.cpp
  src/geodesics.cpp
  src/jet_normals.cpp
  src/parametrization.cpp
  src/roughness.cpp
  src/spectral.cpp
  src/surface_data.cpp
  src/surface_fields.cpp
  src/texture_bake.cpp)
add_library(hopnav::surface_features ALIAS hopnav_surface_features)
# CGAL's point-set processing runs in parallel only when told TBB is there.
target_compile_definitions(hopnav_surface_features PRIVATE CGAL_LINKED_WITH_TBB)
target_include_directories(hopnav_surface_features PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(hopnav_surface_features
  PUBLIC hopnav::dynamics hopnav::raycast hopnav::mesh
  PRIVATE hopnav_warnings hopnav_mesh_cgal hopnav_pcl Spectra::Spectra TBB::tbb)
# CGAL's parametrization solvers need its Eigen support switched on.
set_source_files_properties(src/parametrization.cpp PROPERTIES COMPILE_DEFINITIONS CGAL_EIGEN3_ENABLED)
