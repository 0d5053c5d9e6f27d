#include "hopnav/surface_features/spectral.hpp"

#include <Spectra/MatOp/SparseSymShiftSolve.h>
#include <Spectra/SymEigsShiftSolver.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "hopnav/core/error.hpp"

namespace hopnav::surface_features {

LaplaceBeltrami cotangent_laplacian(const mesh::TriMesh& mesh) {
  const Eigen::Index n = mesh.num_vertices();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(12 * mesh.num_faces()));
  LaplaceBeltrami out;
  out.mass = Eigen::VectorXd::Zero(n);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const int idx[3] = {mesh.faces(f, 0), mesh.faces(f, 1), mesh.faces(f, 2)};
    const Eigen::Vector3d p[3] = {mesh.vertices.row(idx[0]).transpose(), mesh.vertices.row(idx[1]).transpose(),
                                  mesh.vertices.row(idx[2]).transpose()};
    const double area2 = (p[1] - p[0]).cross(p[2] - p[0]).norm();
    if (!(area2 > 0.0)) continue;  // a degenerate face adds nothing
    for (int k = 0; k < 3; ++k) out.mass(idx[k]) += area2 / 6.0;
    for (int k = 0; k < 3; ++k) {
      // The angle at corner k is opposite edge (i, j): weight ½ cot = ½ (a·b)/|a×b|.
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      const double w = 0.5 * (p[i] - p[k]).dot(p[j] - p[k]) / area2;
      t.emplace_back(idx[i], idx[j], -w);
      t.emplace_back(idx[j], idx[i], -w);
      t.emplace_back(idx[i], idx[i], w);
      t.emplace_back(idx[j], idx[j], w);
    }
  }
  out.stiffness.resize(n, n);
  out.stiffness.setFromTriplets(t.begin(), t.end());
  return out;
}

SpectralBasis laplacian_eigenfunctions(const mesh::TriMesh& mesh, const SpectralOptions& options) {
  const Eigen::Index n = mesh.num_vertices();
  if (options.count < 1 || options.count >= n / 2) throw InputError("spectral basis", "eigenpair count must be in 1 .. vertices/2");
  const LaplaceBeltrami lb = cotangent_laplacian(mesh);
  if ((lb.mass.array() <= 0.0).any()) throw InputError("spectral basis", "a vertex has no area (unused or only degenerate faces)");
  const Eigen::VectorXd inv_sqrt = lb.mass.cwiseSqrt().cwiseInverse();
  const Eigen::SparseMatrix<double> a = inv_sqrt.asDiagonal() * lb.stiffness * inv_sqrt.asDiagonal();
  // Shift just below 0 so that A − σI is positive definite; the smallest λ are then the largest
  // |1 / (λ − σ)|. The shift is scaled to the mesh: the first non-zero λ is of order 1/area.
  const double sigma = -1e-3 / lb.mass.sum();
  Spectra::SparseSymShiftSolve<double> op(a);
  // Extra eigenpairs and a wide Krylov space: Lanczos resolves a degenerate eigenvalue's copies
  // one restart at a time (symmetric meshes have exact multiplicities) and could otherwise return
  // a higher eigenvalue in place of a copy it has not found yet.
  const int nev = static_cast<int>(std::min<Eigen::Index>(n / 2, options.count + std::max(8, options.count / 4)));
  const int ncv = static_cast<int>(std::min<Eigen::Index>(n, 3 * nev + 16));
  Spectra::SymEigsShiftSolver<Spectra::SparseSymShiftSolve<double>> eigs(op, nev, ncv, sigma);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestMagn, 2000, options.tolerance, Spectra::SortRule::SmallestAlge);
  if (eigs.info() != Spectra::CompInfo::Successful) throw InternalError("spectral basis: Spectra did not converge");
  const Eigen::VectorXd values = eigs.eigenvalues();
  const Eigen::MatrixXd vectors = eigs.eigenvectors();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(values.size()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::sort(order.begin(), order.end(), [&](Eigen::Index x, Eigen::Index y) { return values(x) < values(y); });
  SpectralBasis out;
  out.eigenvalues.resize(options.count);
  out.eigenfunctions.resize(n, options.count);
  for (Eigen::Index k = 0; k < options.count; ++k) {
    const Eigen::Index src = order[static_cast<std::size_t>(k)];
    out.eigenvalues(k) = std::max(values(src), 0.0);
    Eigen::VectorXd phi = inv_sqrt.cwiseProduct(vectors.col(src));
    phi /= std::sqrt(phi.dot(lb.mass.cwiseProduct(phi)));
    Eigen::Index big = 0;
    phi.cwiseAbs().maxCoeff(&big);
    if (phi(big) < 0.0) phi = -phi;
    out.eigenfunctions.col(k) = phi;
  }
  return out;
}

}  // namespace hopnav::surface_features
