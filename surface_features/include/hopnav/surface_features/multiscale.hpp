#pragma once
/// Multi-scale surface shape at every vertex: jet-fitted normals (CGAL) and roughness (PCL) over
/// neighbourhoods of several sizes — the "local slope variation" smooth features cannot capture.
#include <Eigen/Core>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::surface_features {

struct MultiscaleOptions {
  /// Neighbourhood radii [m]. Each becomes a neighbour count k = max(min_neighbours, ρ π r²),
  /// ρ the mesh's mean vertex density, so that a scale finer than the mesh still has enough
  /// points to fit (a 49k-face Itokawa has about one vertex per 16 m²).
  std::vector<double> scales_m = {2.0, 5.0, 10.0};
  int min_neighbours = 10;
  int jet_degree = 2;  ///< degree of the local jet (osculating polynomial) fit
};

/// The neighbour count that stands for radius `scale_m` on this mesh (see MultiscaleOptions).
int neighbours_for_scale(const mesh::TriMesh& mesh, double scale_m, int min_neighbours);

/// Jet-fitted vertex normals, one matrix per scale (CGAL jet_estimate_normals on the vertex
/// cloud), unit and oriented like `reference` (e.g. the area-weighted normals).
std::vector<Points3> jet_normals(const mesh::TriMesh& mesh, const Points3& reference,
                                        const MultiscaleOptions& options = {});

/// Roughness per vertex, one column per scale.
struct Roughness {
  /// RMS angle [deg] between the neighbours' `normals` and their mean: how much the ground tilts
  /// about within the neighbourhood.
  Eigen::MatrixXd normal_spread_deg;
  /// Surface variation λ₀ / (λ₀ + λ₁ + λ₂) of the neighbourhood's covariance (PCL normal
  /// estimation's curvature): 0 for a plane, 1/3 for isotropic scatter; the relative residual of a
  /// local plane fit.
  Eigen::MatrixXd plane_residual;
};

/// Roughness over the vertex cloud with PCL (k-d tree neighbourhoods, normal estimation).
Roughness roughness(const mesh::TriMesh& mesh, const Points3& normals, const MultiscaleOptions& options = {});

}  // namespace hopnav::surface_features
