// CGAL Heat_method_3 and Surface_mesh_shortest_path: kept in this one file (CGAL dominates build time).
#include "hopnav/surface_features/geodesics.hpp"

#include <CGAL/Heat_method_3/Surface_mesh_geodesic_distances_3.h>
#include <CGAL/Surface_mesh_shortest_path.h>

#include "hopnav/mesh/detail/cgal_mesh.hpp"
#include "hopnav/core/error.hpp"

namespace hopnav::surface_features {

namespace {

using mesh::detail::SurfaceMesh;
using Vertex = SurfaceMesh::Vertex_index;
using HeatMethod = CGAL::Heat_method_3::Surface_mesh_geodesic_distances_3<SurfaceMesh, CGAL::Heat_method_3::Intrinsic_Delaunay>;

SurfaceMesh checked_surface_mesh(const mesh::TriMesh& m, const char* what) {
  if (m.num_faces() == 0) throw InputError(what, "empty mesh");
  SurfaceMesh sm = mesh::detail::to_surface_mesh(m);
  if (sm.number_of_faces() != static_cast<SurfaceMesh::size_type>(m.num_faces()) ||
      sm.number_of_vertices() != static_cast<SurfaceMesh::size_type>(m.num_vertices())) {
    throw InputError(what, "the mesh is not a valid polygon mesh (non-manifold or inconsistently oriented)");
  }
  return sm;
}

}  // namespace

struct GeodesicSolver::Impl {
  SurfaceMesh sm;
  std::unique_ptr<HeatMethod> heat;
  SurfaceMesh::Property_map<Vertex, double> distance;
};

GeodesicSolver::GeodesicSolver(const mesh::TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->sm = checked_surface_mesh(mesh, "geodesics");
  impl_->distance = impl_->sm.add_property_map<Vertex, double>("v:hopnav_distance", 0.0).first;
  impl_->heat = std::make_unique<HeatMethod>(impl_->sm);
}

GeodesicSolver::~GeodesicSolver() = default;
GeodesicSolver::GeodesicSolver(GeodesicSolver&&) noexcept = default;
GeodesicSolver& GeodesicSolver::operator=(GeodesicSolver&&) noexcept = default;

Eigen::VectorXd GeodesicSolver::distances_from(const std::vector<std::int32_t>& sources) {
  const auto n = static_cast<std::int64_t>(impl_->sm.number_of_vertices());
  if (sources.empty()) throw InputError("geodesics", "no source vertex");
  impl_->heat->clear_sources();
  for (std::int32_t s : sources) {
    if (s < 0 || s >= n) throw InputError("geodesics", "source vertex out of range");
    impl_->heat->add_source(Vertex(static_cast<SurfaceMesh::size_type>(s)));
  }
  impl_->heat->estimate_geodesic_distances(impl_->distance);
  Eigen::VectorXd d(n);
  for (Vertex v : impl_->sm.vertices()) d(static_cast<Eigen::Index>(v.idx())) = impl_->distance[v];
  return d;
}

Eigen::VectorXd exact_geodesic_distances(const mesh::TriMesh& mesh, std::int32_t source) {
  using Traits = CGAL::Surface_mesh_shortest_path_traits<mesh::detail::Kernel, SurfaceMesh>;
  using ShortestPath = CGAL::Surface_mesh_shortest_path<Traits>;
  const SurfaceMesh sm = checked_surface_mesh(mesh, "exact geodesics");
  if (source < 0 || source >= mesh.num_vertices()) throw InputError("exact geodesics", "source vertex out of range");
  ShortestPath paths(sm);
  paths.add_source_point(Vertex(static_cast<SurfaceMesh::size_type>(source)));
  paths.build_sequence_tree();
  Eigen::VectorXd d(mesh.num_vertices());
  for (Vertex v : sm.vertices()) d(static_cast<Eigen::Index>(v.idx())) = paths.shortest_distance_to_source_points(v).first;
  return d;
}

}  // namespace hopnav::surface_features
