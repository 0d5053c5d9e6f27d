#pragma once
/// Everything per vertex that feature maps are built from, computed once per body.
#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/dynamics/rotation.hpp"
#include "hopnav/mesh/tri_mesh.hpp"
#include "hopnav/surface_features/multiscale.hpp"
#include "hopnav/surface_features/parametrization.hpp"
#include "hopnav/surface_features/spectral.hpp"
#include "hopnav/surface_features/surface_fields.hpp"

namespace hopnav::surface_features {

struct SurfaceDataOptions {
  SlopeOptions slope;
  MultiscaleOptions multiscale;
  SpectralOptions spectral;
  ParametrizationOptions parametrization;
  bool parametrize = true;  ///< compute the parametrization (stage "parametrization")
};

/// Per-vertex surface fields of one body (body frame, SI; angles in degrees).
struct SurfaceData {
  mesh::TriMesh mesh;
  SlopeFields slope;                      ///< area-weighted normals, g_eff, geopotential, slope
  std::vector<double> scales_m;           ///< the multi-scale radii
  Eigen::MatrixXd slope_multiscale_deg;   ///< slope of the jet normals, one column per scale
  Roughness roughness;                    ///< normal spread and plane residual per scale
  SpectralBasis spectral;                 ///< Laplace–Beltrami eigenpairs
  /// Per-vertex (u, v) in [0, 1]² from the surface parametrization (empty when not computed).
  Eigen::MatrixX2d uv;
  /// The parametrization itself: per-corner uv (the texture atlas) and its distortion figures.
  Parametrization parametrization;
};

/// Stages of preprocessing, with the seconds each took.
using StageTimings = std::map<std::string, double>;
/// Called with a stage's name as it starts.
using StageProgress = std::function<void(const std::string&)>;

/// Slope fields ("slope"), multi-scale slope and roughness ("multiscale"), the spectral basis
/// ("spectral") and the parametrization ("parametrization") of `mesh` in `field` rotating with `rotation`; each stage's wall time is added to
/// `timings` when given.
SurfaceData compute_surface_data(const mesh::TriMesh& mesh, const dynamics::GravityField& field,
                                 const dynamics::Rotation& rotation, const SurfaceDataOptions& options = {},
                                 StageTimings* timings = nullptr, const StageProgress& progress = {});

}  // namespace hopnav::surface_features
