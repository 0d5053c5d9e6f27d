// CGAL point-set processing: kept in this one file (CGAL dominates build time).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/jet_estimate_normals.h>
#include <CGAL/property_map.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "hopnav/core/error.hpp"
#include "hopnav/surface_features/multiscale.hpp"

namespace hopnav::surface_features {

int neighbours_for_scale(const mesh::TriMesh& mesh, double scale_m, int min_neighbours) {
  if (!(scale_m > 0.0) || min_neighbours < 3) throw InputError("multi-scale", "scales must be positive and min_neighbours >= 3");
  Eigen::MatrixX3d n;
  Eigen::VectorXd area;
  mesh::face_normals_and_areas(mesh, n, area);
  const double density = static_cast<double>(mesh.num_vertices()) / std::max(area.sum(), 1e-300);
  const double k = density * std::numbers::pi * scale_m * scale_m;
  return static_cast<int>(std::clamp(k, static_cast<double>(min_neighbours), static_cast<double>(std::max<Eigen::Index>(mesh.num_vertices() - 1, 3))));
}

std::vector<Points3> jet_normals(const mesh::TriMesh& mesh, const Points3& reference, const MultiscaleOptions& options) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using PointNormal = std::pair<Kernel::Point_3, Kernel::Vector_3>;
  if (reference.rows() != mesh.num_vertices()) throw InputError("jet normals", "one reference normal per vertex is needed");
  std::vector<Points3> out;
  for (double scale : options.scales_m) {
    const int k = neighbours_for_scale(mesh, scale, options.min_neighbours);
    std::vector<PointNormal> points;
    points.reserve(static_cast<std::size_t>(mesh.num_vertices()));
    for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
      points.emplace_back(Kernel::Point_3(mesh.vertices(v, 0), mesh.vertices(v, 1), mesh.vertices(v, 2)), Kernel::Vector_3(0, 0, 0));
    }
    CGAL::jet_estimate_normals<CGAL::Parallel_if_available_tag>(
        points, static_cast<unsigned int>(k),
        CGAL::parameters::point_map(CGAL::First_of_pair_property_map<PointNormal>())
            .normal_map(CGAL::Second_of_pair_property_map<PointNormal>())
            .degree_fitting(static_cast<unsigned int>(options.jet_degree)));
    Points3 normals(mesh.num_vertices(), 3);
    for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
      const auto& nv = points[static_cast<std::size_t>(v)].second;
      Eigen::RowVector3d n(nv.x(), nv.y(), nv.z());
      const double len = n.norm();
      n = len > 0.0 ? Eigen::RowVector3d(n / len) : reference.row(v);
      // Jet normals are unoriented: take the side of the reference normal.
      normals.row(v) = n.dot(reference.row(v)) < 0.0 ? Eigen::RowVector3d(-n) : n;
    }
    out.push_back(std::move(normals));
  }
  return out;
}

}  // namespace hopnav::surface_features
