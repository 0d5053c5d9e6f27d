#include "hopnav/surface_features/surface_fields.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hopnav/core/error.hpp"

namespace hopnav::surface_features {

Eigen::VectorXd slope_against(const Points3& normals, const Points3& g_eff) {
  if (normals.rows() != g_eff.rows()) throw InputError("slope", "normals and gravity differ in length");
  Eigen::VectorXd slope(normals.rows());
  for (Eigen::Index v = 0; v < normals.rows(); ++v) {
    const Eigen::Vector3d up = -g_eff.row(v).transpose();
    const double c = normals.row(v).dot(up) / std::max(up.norm() * normals.row(v).norm(), 1e-300);
    slope(v) = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / std::numbers::pi;
  }
  return slope;
}

SlopeFields compute_slope_fields(const mesh::TriMesh& mesh, const dynamics::GravityField& field,
                                 const dynamics::Rotation& rotation, const SlopeOptions& options) {
  if (!(options.offset_m >= 0.0)) throw InputError("slope", "offset must be non-negative");
  SlopeFields out;
  out.normal = mesh::area_weighted_vertex_normals(mesh);
  const Eigen::Index n = mesh.num_vertices();
  out.g_eff.resize(n, 3);
  out.geopotential.resize(n);
  tbb::parallel_for(Eigen::Index{0}, n, [&](Eigen::Index v) {
    const Eigen::Vector3d r = mesh.vertices.row(v).transpose() + options.offset_m * out.normal.row(v).transpose();
    double u = 0.0;
    Eigen::Vector3d g;
    field.potential_acceleration(r, u, g);
    out.g_eff.row(v) = (g - rotation.omega.cross(rotation.omega.cross(r))).transpose();
    out.geopotential(v) = u + rotation.centrifugal_potential(r);
  });
  out.slope_deg = slope_against(out.normal, out.g_eff);
  return out;
}

}  // namespace hopnav::surface_features
