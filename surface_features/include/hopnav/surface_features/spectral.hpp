#pragma once
/// The Laplace–Beltrami operator of a surface mesh and its low eigenfunctions: a smooth, intrinsic,
/// seam-free basis for functions on the surface (proto-value functions).
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::surface_features {

/// Discrete Laplace–Beltrami: cotangent stiffness L (symmetric, positive semi-definite, rows sum
/// to 0, [1]) and lumped barycentric mass M (a third of the incident face areas, [m²]), so that
/// L φ = λ M φ approximates −Δφ = λφ with λ in [1/m²].
struct LaplaceBeltrami {
  Eigen::SparseMatrix<double> stiffness;
  Eigen::VectorXd mass;
};

/// Assembled by hand: neither CGAL nor Eigen exposes the cotangent matrix itself.
LaplaceBeltrami cotangent_laplacian(const mesh::TriMesh& mesh);

struct SpectralOptions {
  int count = 64;  ///< eigenpairs, the constant one (λ = 0) first
  double tolerance = 1e-10;  ///< Spectra's relative convergence tolerance
};

struct SpectralBasis {
  Eigen::VectorXd eigenvalues;  ///< ascending [1/m²]
  /// One column per eigenvalue, per vertex; mass-orthonormal: Φᵀ M Φ = I (so values scale as
  /// 1/√area), sign fixed so that the largest-magnitude entry of each column is positive.
  Eigen::MatrixXd eigenfunctions;
};

/// The first `count` eigenpairs of L φ = λ M φ by Spectra's shift-invert Lanczos on the
/// symmetric M^{−1/2} L M^{−1/2}. Throws InputError for too few vertices; InternalError if
/// Spectra does not converge.
SpectralBasis laplacian_eigenfunctions(const mesh::TriMesh& mesh, const SpectralOptions& options = {});

}  // namespace hopnav::surface_features
