#include "hopnav/surface_features/surface_data.hpp"

namespace hopnav::surface_features {

SurfaceData compute_surface_data(const mesh::TriMesh& mesh, const dynamics::GravityField& field,
                                 const dynamics::Rotation& rotation, const SurfaceDataOptions& options) {
  SurfaceData d;
  d.mesh = mesh;
  d.slope = compute_slope_fields(mesh, field, rotation, options.slope);
  d.scales_m = options.multiscale.scales_m;
  const std::vector<mesh::Vertices> jets = jet_normals(mesh, d.slope.normal, options.multiscale);
  d.slope_multiscale_deg.resize(mesh.num_vertices(), static_cast<Eigen::Index>(jets.size()));
  for (std::size_t s = 0; s < jets.size(); ++s) d.slope_multiscale_deg.col(static_cast<Eigen::Index>(s)) = slope_against(jets[s], d.slope.g_eff);
  d.roughness = roughness(mesh, d.slope.normal, options.multiscale);
  d.spectral = laplacian_eigenfunctions(mesh, options.spectral);
  return d;
}

}  // namespace hopnav::surface_features
