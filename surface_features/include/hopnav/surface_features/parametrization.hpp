#pragma once
/// A map of the whole closed surface into the unit square: the texture atlas for exported value
/// maps and (u, v) coordinates for features.
#include <Eigen/Core>
#include <string>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::surface_features {

enum class ParametrizationMethod {
  arap,               ///< as-rigid-as-possible from an LSCM start: even texel density (default)
  lscm,               ///< least-squares conformal: angles kept best, areas up to ~3x off
  mean_value_square,  ///< mean-value coordinates onto a square border: cannot flip, most distortion
};

struct ParametrizationOptions {
  ParametrizationMethod method = ParametrizationMethod::arap;
  /// When the chosen map flips or overlaps a triangle, retry with mean_value_square.
  bool fallback = true;
};

/// The closed genus-0 surface is cut along the shortest edge path between its two extreme vertices
/// along the longest principal axis (one simple path: a disk with no triangle wholly on the cut),
/// mapped with CGAL Surface_mesh_parameterization, and scaled uniformly into [0, 1]².
struct Parametrization {
  /// Per face corner: row 3f + k is (u, v) of corner k of face f (seam vertices differ by side).
  Eigen::MatrixX2d corner_uv;
  /// Per vertex: (u, v) of one of its corners (either side on the seam), for features.
  Eigen::MatrixX2d vertex_uv;
  std::string method;            ///< the method that produced the map
  int seam_edges = 0;
  int flipped = 0;               ///< faces with non-positive uv area (0 on success)
  double overlap = 0.0;          ///< fraction of covered 1024² texels covered twice (0 on success)
  double angle_error_mean_deg = 0.0, angle_error_max_deg = 0.0;  ///< |3D corner angle − uv corner angle|
  double conformal_mean = 0.0;   ///< area-weighted mean σ₁/σ₂ of the per-face Jacobian (1 = conformal)
  double area_log2_mean = 0.0;   ///< area-weighted mean |log₂(uv area / 3D area)| (areas normalized)
  double fill = 0.0;             ///< fraction of the unit square covered
};

/// Throws InputError for a mesh that is not closed genus 0, InternalError when no method gives a
/// valid map.
Parametrization parametrize(const mesh::TriMesh& mesh, const ParametrizationOptions& options = {});

}  // namespace hopnav::surface_features
