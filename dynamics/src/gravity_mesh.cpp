#include "hopnav/dynamics/gravity_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <oneapi/tbb/parallel_for.h>

#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/mesh/surface_sampling.hpp"

namespace hopnav::dynamics {

GravityMeshError compare_gravity_models(const PolyhedralGravity& fine, const PolyhedralGravity& coarse,
                                        const mesh::TriMesh& surface, double height_m, std::int64_t max_points) {
  Eigen::MatrixX3d normals;
  Eigen::VectorXd areas;
  mesh::face_normals_and_areas(surface, normals, areas);
  const std::int64_t faces = surface.num_faces();
  const std::int64_t count = std::min(faces, max_points);
  Points3 points(count, 3);
  for (std::int64_t k = 0; k < count; ++k) {
    const Eigen::Index f = static_cast<Eigen::Index>(k * faces / count);
    const Eigen::RowVector3d centroid = mesh::face_centroid(surface, f).transpose();
    points.row(k) = centroid + height_m * normals.row(f);
  }
  Eigen::VectorXd u_fine, u_coarse;
  Points3 g_fine, g_coarse;
  fine.evaluate_batch(points, u_fine, g_fine);
  coarse.evaluate_batch(points, u_coarse, g_coarse);
  GravityMeshError e;
  e.points = count;
  e.height_m = height_m;
  double sum = 0.0;
  for (std::int64_t k = 0; k < count; ++k) {
    const Eigen::Vector3d a = g_fine.row(k).transpose(), b = g_coarse.row(k).transpose();
    const double rel = (a - b).norm() / a.norm();
    e.max_relative = std::max(e.max_relative, rel);
    sum += rel * rel;
    const double c = std::clamp(a.dot(b) / (a.norm() * b.norm()), -1.0, 1.0);
    e.max_angle_deg = std::max(e.max_angle_deg, std::acos(c) * 180.0 / std::numbers::pi);
  }
  e.rms_relative = count > 0 ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
  return e;
}

NearSurfaceError compare_near_surface(const GravityField& model, const GravityField& reference, const mesh::TriMesh& surface,
                                      double layer_m, std::int64_t points, std::uint64_t seed) {
  if (!(layer_m > 0.0) || !std::isfinite(layer_m) || points < 3) throw InputError("field validation", "the layer must be positive and points at least 3");
  Eigen::MatrixX3d normals;
  Eigen::VectorXd areas;
  mesh::face_normals_and_areas(surface, normals, areas);
  const Points3 vertex_normal = mesh::area_weighted_vertex_normals(surface);
  // Face points as mesh::sample_surface draws them (area-uniform), one for every third point.
  const mesh::SurfaceSamples on_faces = mesh::sample_surface(surface, static_cast<Eigen::Index>((points + 2) / 3), seed);
  Points3 at(points, 3);
  std::vector<int> kind(static_cast<std::size_t>(points));
  std::vector<double> height(static_cast<std::size_t>(points));
  for (std::int64_t i = 0; i < points; ++i) {
    core::Rng rng(seed, static_cast<std::uint64_t>(i));
    const int k = static_cast<int>(i % 3);
    Eigen::Vector3d p, n;
    if (k == 0) {  // a face interior, area-uniform
      const auto j = static_cast<Eigen::Index>(i / 3);
      p = on_faces.points.row(j).transpose();
      n = normals.row(on_faces.faces(j)).transpose();
    } else if (k == 1) {  // an edge: a face's edge, its neighbour's normal through the vertices' mean
      const auto face = static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(surface.num_faces())));
      const int e = static_cast<int>(rng.below(3));
      const Eigen::Index va = surface.faces(face, e), vb = surface.faces(face, (e + 1) % 3);
      const double s = rng.uniform();
      p = (1.0 - s) * surface.vertices.row(va).transpose() + s * surface.vertices.row(vb).transpose();
      n = (vertex_normal.row(va) + vertex_normal.row(vb)).normalized().transpose();
    } else {  // a vertex
      const auto v = static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(surface.num_vertices())));
      p = surface.vertices.row(v).transpose();
      n = vertex_normal.row(v).transpose();
    }
    height[static_cast<std::size_t>(i)] = rng.uniform(1e-6, 1.0) * layer_m;
    at.row(i) = (p + height[static_cast<std::size_t>(i)] * n).transpose();
    kind[static_cast<std::size_t>(i)] = k;
  }
  std::vector<double> rel(static_cast<std::size_t>(points));
  tbb::parallel_for(std::int64_t{0}, points, [&](std::int64_t i) {
    const Eigen::Vector3d x = at.row(i).transpose();
    const Eigen::Vector3d a = reference.acceleration(x), b = model.acceleration(x);
    rel[static_cast<std::size_t>(i)] = (a - b).norm() / a.norm();
  });
  NearSurfaceError e;
  e.points = points;
  e.layer_m = layer_m;
  double sum = 0.0;
  double* by_kind[3] = {&e.max_relative_faces, &e.max_relative_edges, &e.max_relative_vertices};
  for (std::int64_t i = 0; i < points; ++i) {
    const double r = rel[static_cast<std::size_t>(i)];
    sum += r * r;
    double& m = *by_kind[kind[static_cast<std::size_t>(i)]];
    m = std::max(m, r);
    if (r > e.max_relative) {
      e.max_relative = r;
      e.worst_height_m = height[static_cast<std::size_t>(i)];
    }
  }
  e.rms_relative = std::sqrt(sum / static_cast<double>(points));
  std::vector<double> sorted = rel;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(points - 1)), sorted.end());
  e.p99_relative = sorted[static_cast<std::size_t>(0.99 * static_cast<double>(points - 1))];
  return e;
}

}  // namespace hopnav::dynamics
