#pragma once
/// Geodesic distances over a closed surface mesh.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::surface_features {

/// Heat-method geodesic distances (Crane et al. 2013) on the intrinsic Delaunay triangulation,
/// through CGAL Heat_method_3. The factorizations are computed once, at construction, and
/// reused for every source set. Distances in metres along the surface. Not thread-safe (the
/// source set is state); use one solver per thread.
class GeodesicSolver {
 public:
  /// Throws InputError when the mesh is not a valid closed polygon mesh.
  explicit GeodesicSolver(const mesh::TriMesh& mesh);
  ~GeodesicSolver();
  GeodesicSolver(GeodesicSolver&&) noexcept;
  GeodesicSolver& operator=(GeodesicSolver&&) noexcept;
  GeodesicSolver(const GeodesicSolver&) = delete;
  GeodesicSolver& operator=(const GeodesicSolver&) = delete;

  /// Distance [m] from the nearest of `sources` (vertex indices) to every vertex.
  [[nodiscard]] Eigen::VectorXd distances_from(const std::vector<std::int32_t>& sources);
  [[nodiscard]] Eigen::VectorXd distances_from(std::int32_t source) { return distances_from(std::vector<std::int32_t>{source}); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Exact polyhedral geodesic distances [m] from one vertex to every vertex (CGAL
/// Surface_mesh_shortest_path, Chen–Han / Xin–Wang); slow, for verification.
Eigen::VectorXd exact_geodesic_distances(const mesh::TriMesh& mesh, std::int32_t source);

}  // namespace hopnav::surface_features
