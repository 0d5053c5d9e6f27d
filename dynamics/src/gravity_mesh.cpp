#include "hopnav/dynamics/gravity_mesh.hpp"

#include <cmath>
#include <numbers>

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
    const Eigen::RowVector3d centroid =
        (surface.vertices.row(surface.faces(f, 0)) + surface.vertices.row(surface.faces(f, 1)) + surface.vertices.row(surface.faces(f, 2))) / 3.0;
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

}  // namespace hopnav::dynamics
