# Hand-written parsers, listed apart so that the fuzz targets can compile them on their own.
set(HOPNAV_MESH_PARSER_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/parsers.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/tri_mesh.cpp
  CACHE INTERNAL "")

# Internal CGAL glue (TriMesh <-> Surface_mesh) for the .cpp files of any module that uses CGAL;
# never reachable from a public header.
add_library(hopnav_mesh_cgal INTERFACE)
target_include_directories(hopnav_mesh_cgal INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/detail>)
target_link_libraries(hopnav_mesh_cgal INTERFACE CGAL::CGAL)

hopnav_add_module(mesh
  SOURCES
  ${HOPNAV_MESH_PARSER_SOURCES}
  src/assimp_io.cpp
  src/cgal_checks.cpp
  src/distance.cpp
  src/field_ply.cpp
  src/format_checks.cpp
  src/generate.cpp
  src/isolated.cpp
  src/load.cpp
  src/mass_properties.cpp
  src/point_cloud.cpp
  src/ply_format.cpp
  src/point_orientation.cpp
  src/remesh.cpp
  src/repair.cpp
  src/surface_sampling.cpp
  src/textured_export.cpp
  src/validate.cpp
  PUBLIC hopnav::core Eigen3::Eigen
  PRIVATE hopnav_mesh_cgal TBB::tbb assimp::assimp hopnav_pcl $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
# nlohmann_json is header-only: needed to build (glTF checks), not by users of the installed package.
# CGAL uses TBB for its parallel algorithms only when told so.
target_compile_definitions(hopnav_mesh PRIVATE CGAL_LINKED_WITH_TBB)
