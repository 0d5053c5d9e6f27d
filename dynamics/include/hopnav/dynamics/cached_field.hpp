#pragma once
/// A fast, precomputed gravity field for propagation near the body.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/hdf5_file.hpp"

namespace hopnav::raycast {
class Scene;
}  // namespace hopnav::raycast

namespace hopnav::dynamics {

struct CachedFieldOptions {
  /// Height of the flight region above the surface [m]; negative: the volume-equivalent radius.
  double altitude_m = -1.0;
  /// Edge of the Hermite cells next to the surface, and of the fitted cells the surface crosses
  /// [m]; negative: volume-equivalent radius / 40. The flight region's accuracy (max relative g
  /// error ≤ 1e-3) is what the defaults were chosen for.
  double surface_cell_m = -1.0;
  /// Away from the surface a cell may grow to `grading` × its distance from the surface, up to
  /// `max_cell_m` (negative: volume-equivalent radius / 10) in the flight region and, beyond it,
  /// up to `far_ratio` × its distance from the centre of mass (the field's own scale there).
  double grading = 1.0;
  double max_cell_m = -1.0;
  double far_ratio = 0.15;
  /// Beyond the flight region the tables may continue, with cells growing with distance (relative
  /// g error up to about 1e-3 there), out to this distance from the centre of mass [m], so that high hops
  /// and escapes stay cheap; 0 (default): no extension, the exact model answers beyond the region;
  /// negative: 4 × the largest vertex distance (the hop simulator's default escape radius).
  double outer_radius_m = 0.0;
  /// Cells the surface crosses hold a harmonic polynomial of this degree, fitted to the exact
  /// field at `fit_samples` points outside the body in the cell.
  int fit_degree = 5;
  int fit_samples = 48;
  /// A fitted cell whose fit misses its samples by more than `fit_tolerance` (relative, in g) is
  /// split in eight, up to `fit_levels` times (sharp edges and boulders need small cells).
  double fit_tolerance = 3e-4;
  int fit_levels = 2;
  /// In fitted cells the exact contribution of the faces within this many cell edges is computed
  /// directly at each sample; the rest of the body's field is smooth there and fitted from the
  /// cell's corners.
  double near_radius_cells = 4.0;
  /// Beyond the tables and at least `far_radius_ratio` × the largest vertex distance from the
  /// centre of mass, a multipole series of this degree (fitted to the exact field) answers instead
  /// of the exact model: the series converges like (1/ratio)^(degree+1), about 5e-6 relative with
  /// the defaults. 0: the exact model answers everywhere beyond the tables.
  int far_degree = 10;
  double far_radius_ratio = 3.0;
  std::uint64_t seed = 1;
};

struct CachedFieldStats {
  std::int64_t nodes = 0;          ///< lattice points with exact U, g and gradient tensor
  std::int64_t hermite_cells = 0;  ///< cells interpolated by tricubic Hermite
  std::int64_t fitted_cells = 0;   ///< cells the surface passes through (polynomial fit)
  std::int64_t split_fits = 0;     ///< fitted cells split for accuracy
  double worst_fit_residual = 0.0; ///< largest relative g misfit at the samples of a kept fit
  std::int64_t inside_cells = 0;   ///< cells wholly inside the body (no data)
  std::int64_t hanging_nodes = 0;  ///< nodes constrained to a larger neighbour's interpolant
  std::int64_t bytes = 0;          ///< memory held by the field's tables
  double build_seconds = 0.0;
  double tree_seconds = 0.0;   ///< octree construction
  double node_seconds = 0.0;   ///< exact evaluation at the lattice nodes
  double fit_seconds = 0.0;    ///< fitted cells
  double surface_cell_m = 0.0;
  double altitude_m = 0.0;
  double outer_radius_m = 0.0;
  /// The exact kernel the node values came from (PolyhedralGravity::kernel_name() at build time):
  /// kernels agree to rounding, so tables built on CPUs of another width differ in the last bits.
  std::string kernel;
};

/// U and g from an adaptive octree over the flight region (from the surface up to `altitude_m`):
/// cells clear of the body interpolate U with tricubic Hermite from exact U, ∇U and mixed second
/// derivatives at their corners (C¹ inside a cell and across equal neighbours; across cells of
/// different size only to the interpolation error); cells the surface crosses, where the exact
/// field is not smooth across the body, hold a harmonic polynomial fitted to the exact field outside
/// the body, continuous with their neighbours only to the fit's misfit. So the field is C⁰ to table
/// accuracy, not C¹, and free flight keeps the Jacobi integral to ~1e-4 relative near the surface
/// (1e-9 with the exact model; Hop.FreeFlightConservesTheJacobiIntegral). Its held-out error 0–10 cm
/// above the surface is measured by preprocess (compare_near_surface) and stored in the body file. Far beyond the tables a multipole series answers,
/// between the tables and the series the exact model. The field is for flight outside the
/// polyhedron it was built from (a hop's contact mesh should be its gravity mesh): inside, fitted
/// cells continue the exterior fit, which is not the interior field (errors reach orders of
/// magnitude 0.5 m down), and cells wholly inside answer with a point mass — cheap, finite values
/// for the integrator's trial stages that cross the surface before a contact is localized, never
/// used for an accepted state. Holds a reference to `exact`, which must outlive it.
class CachedField final : public GravityField {
 public:
  /// Builds the field in parallel (TBB). Deterministic for given options, whatever the threads.
  /// `surface` (metres, body frame; null: exact's own mesh) is the contact mesh when the gravity
  /// model uses a simplified copy of it (preprocess --gravity-faces): the flight region and inside
  /// tests then follow the contact surface, the values the gravity mesh's exact field outside both
  /// bodies; in the thin gaps where the gravity mesh bulges out of the contact surface the fitted
  /// cells continue its exterior field (no mass is really there). The gaps must be thin against
  /// the surface cells: a cell none of whose samples lies outside both bodies fits the interior
  /// field instead, and a Hermite cell wholly inside a gap interpolates interior values. `surface`
  /// is only read during construction. `surface_scene`, when given, is a scene of that surface
  /// (of exact's mesh without one), used instead of building another.
  CachedField(const PolyhedralGravity& exact, const CachedFieldOptions& options = {}, const mesh::TriMesh* surface = nullptr,
              const raycast::Scene* surface_scene = nullptr);

  void potential_acceleration(const Eigen::Vector3d& x, double& potential,
                              Eigen::Vector3d& acceleration) const override;
  /// True when x is answered from the tables (not by the exact fallback).
  [[nodiscard]] bool covers(const Eigen::Vector3d& x) const;

  [[nodiscard]] const CachedFieldStats& stats() const { return stats_; }
  [[nodiscard]] const CachedFieldOptions& options() const { return options_; }
  [[nodiscard]] const PolyhedralGravity& exact() const { return *exact_; }

  /// Writes the tables into `group` of an open HDF5 file, with the body digest, density, G and
  /// options, so that load() can refuse a mismatching body.
  void save(core::H5File& file, const std::string& group = "/gravity/cached_field") const;
  /// Reads tables written by save(). Throws InputError naming the file when they are absent,
  /// corrupt, or were built for another gravity mesh, contact surface (`surface` as in the
  /// constructor), density or G (it never rebuilds silently).
  static CachedField load(const core::H5File& file, const PolyhedralGravity& exact,
                          const std::string& group = "/gravity/cached_field", const mesh::TriMesh* surface = nullptr);

 private:
  CachedField() = default;
  struct Leaf;
  struct Builder;  // the constructor's steps (cached_field.cpp)
  [[nodiscard]] bool locate(const Eigen::Vector3d& x, std::int32_t& code, Eigen::Vector3d& local, double& size) const;
  void evaluate_hermite(std::int32_t cell, const Eigen::Vector3d& local, double size, double& u, Eigen::Vector3d& g) const;
  /// U, Ux, Uy, Uz, Uxy, Uxz, Uyz of a Hermite cell's interpolant at local t ∈ [0, 1]³.
  void hermite_derivatives(std::int32_t cell, const Eigen::Vector3d& t, double size, double out[7]) const;
  void evaluate_fit(std::int32_t cell, const Eigen::Vector3d& local, double size, double& u, Eigen::Vector3d& g) const;
  void far_field(const Eigen::Vector3d& x, double& u, Eigen::Vector3d& g) const;

  const PolyhedralGravity* exact_ = nullptr;
  CachedFieldOptions options_;
  CachedFieldStats stats_;
  std::string digest_;          // the gravity mesh
  std::string surface_digest_;  // the contact surface, when it is not the gravity mesh
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_ = 1.0;   // finest lattice step [m] (the smallest fitted cell)
  double root_ = 1.0;   // root cell edge [m]
  int depth_ = 0;       // lattice levels below a root
  std::array<std::int32_t, 3> dims_{0, 0, 0};  // root grid
  std::vector<std::int32_t> roots_;     // entry per root cell
  std::vector<std::int32_t> tree_;      // children, 8 per internal cell
  std::vector<std::int32_t> hermite_nodes_;  // 8 node ids per Hermite cell
  std::vector<double> hermite_uxyz_;    // 8 third mixed derivatives per Hermite cell
  std::vector<double> nodes_;           // 8 per node: U, gx, gy, gz, Txy, Txz, Tyz, inside flag
  std::vector<double> fits_;            // monomial coefficients per fitted cell
  int fit_terms_ = 0;
  // Beyond the tables: the multipole series (coefficients empty when disabled).
  Eigen::Vector3d far_centre_ = Eigen::Vector3d::Zero();
  double far_radius_ = 0.0;
  std::vector<double> far_coefficients_;
};

}  // namespace hopnav::dynamics
