hopnav_add_module(surface_features
  SOURCES
    src/body.cpp
    src/body_file.cpp
    src/feature_map.cpp
    src/geodesics.cpp
    src/jet_normals.cpp
    src/parametrization.cpp
    src/preprocess.cpp
    src/roughness.cpp
    src/spectral.cpp
    src/surface_data.cpp
    src/surface_fields.cpp
    src/texture_bake.cpp
  PUBLIC hopnav::dynamics hopnav::viz hopnav::raycast hopnav::mesh
  PRIVATE hopnav_mesh_cgal hopnav_pcl Spectra::Spectra TBB::tbb fmt::fmt)
# CGAL's point-set processing runs in parallel only when told TBB is there.
target_compile_definitions(hopnav_surface_features PRIVATE CGAL_LINKED_WITH_TBB)
# CGAL's parametrization solvers need its Eigen support switched on.
set_source_files_properties(src/parametrization.cpp PROPERTIES COMPILE_DEFINITIONS CGAL_EIGEN3_ENABLED)
