#include "hopnav/surface_features/surface_data.hpp"

#include <chrono>

namespace hopnav::surface_features {

SurfaceData compute_surface_data(const mesh::TriMesh& mesh, const dynamics::GravityField& field,
                                 const dynamics::Rotation& rotation, const SurfaceDataOptions& options, StageTimings* timings,
                                 const StageProgress& progress) {
  auto start = std::chrono::steady_clock::now();
  auto stage = [&](const std::string& name) {
    if (progress) progress(name);
    start = std::chrono::steady_clock::now();
  };
  auto done = [&](const std::string& name) {
    if (timings) (*timings)[name] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  SurfaceData d;
  d.mesh = mesh;
  stage("slope");
  d.slope = compute_slope_fields(mesh, field, rotation, options.slope);
  done("slope");
  stage("multiscale");
  d.scales_m = options.multiscale.scales_m;
  const std::vector<Points3> jets = jet_normals(mesh, d.slope.normal, options.multiscale);
  d.slope_multiscale_deg.resize(mesh.num_vertices(), static_cast<Eigen::Index>(jets.size()));
  for (std::size_t s = 0; s < jets.size(); ++s) d.slope_multiscale_deg.col(static_cast<Eigen::Index>(s)) = slope_against(jets[s], d.slope.g_eff);
  d.roughness = roughness(mesh, d.slope.normal, options.multiscale);
  done("multiscale");
  stage("spectral");
  d.spectral = laplacian_eigenfunctions(mesh, options.spectral);
  done("spectral");
  if (options.parametrize) {
    stage("parametrization");
    d.parametrization = parametrize(mesh, options.parametrization);
    d.uv = d.parametrization.vertex_uv;
    done("parametrization");
  }
  return d;
}

}  // namespace hopnav::surface_features
