#pragma once
/// Per-vertex physical fields of a body's surface: effective gravity, geopotential and slope.
#include <Eigen/Core>

#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/dynamics/rotation.hpp"
#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::surface_features {

struct SlopeOptions {
  /// The field is evaluated this far outside each vertex along its normal [m]: the exact
  /// polyhedral formulas are singular on vertices and edges, and a rover sits above the facets.
  double offset_m = 1e-2;
};

/// Per-vertex fields, body-fixed rotating frame, SI.
struct SlopeFields {
  Points3 normal;           ///< area-weighted vertex normals (unit, outward)
  Points3 g_eff;            ///< effective gravity g − ω×(ω×r) [m/s²]
  Eigen::VectorXd geopotential;    ///< U_eff = U + ½|ω×r|² [m²/s²] (U > 0 convention, g_eff = ∇U_eff)
  Eigen::VectorXd slope_deg;       ///< angle between the outward normal and −g_eff [deg], 0–180
};

/// Slope of each direction field `normals` (rows, unit) against −g_eff [deg].
Eigen::VectorXd slope_against(const Points3& normals, const Points3& g_eff);

/// Effective gravity, geopotential and slope at every vertex (parallel over vertices).
SlopeFields compute_slope_fields(const mesh::TriMesh& mesh, const dynamics::GravityField& field,
                                 const dynamics::Rotation& rotation, const SlopeOptions& options = {});

}  // namespace hopnav::surface_features
