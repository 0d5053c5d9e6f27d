#pragma once
/// Feature maps φ(s): a state (any point on or within a few cm of the surface) to a feature vector
/// for value-function learning.
#include "hopnav/core/matrix_types.hpp"
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hopnav/surface_features/surface_data.hpp"

namespace hopnav::raycast {
class Scene;
}

namespace hopnav::surface_features {

class Body;

/// A goal or hazard region: a ball on the surface.
struct Site {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< [m, body frame]; the feature map snaps it to the surface
  double radius_m = 1.0;
};

/// Kept for one release: every module now names n×3 rows hopnav::Points3 (core/matrix_types.hpp).
using StateRows [[deprecated("use hopnav::Points3")]] = Points3;

/// A composable feature map, fixed at construction. The spec joins families with '+':
///   xyz-monomials:k     the reference work's monomials of (x, y, z) up to degree k, (k+3 choose 3) − 1
///   euclid-sites        per site: Euclidean distance d, exp(−d/ρ), [d ≤ ρ], 1/(1 + d/ρ) (ρ its radius)
///   geodesic-sites      the same four on heat-method geodesic distance
///   geodesic-bearing[:N] per site (or the first N): cos β, sin β, and both times exp(−d/4ρ) and
///                       d/d_max, β the direction of the geodesic toward the site in the launch
///                       frame (from the heading reference: `heading_axis` on the tangent plane)
///   uv-monomials:k      monomials of the parametrization's (u, v) up to degree k (needs uv)
///   laplacian:m         the first m non-constant Laplace–Beltrami eigenfunctions
///   slope, slope-multiscale, roughness, geopotential   the per-vertex surface fields
///   pca:n(SPEC)         the first n principal components of SPEC's features (over the vertices)
///   geodesic-kernel:M   a partition of unity over M centres (farthest-point sampling in geodesic
///                       distance from the sites): Gaussian weights of the geodesic distance,
///                       summing to 1 at every state and not rescaled (the kernel averager's);
///   geodesic-kernel:M:R the same, sampled R times finer near the sites (local bandwidth)
/// Every other feature is scaled to [0, 1] by its range over the body's vertices (and clamped), and a
/// constant feature comes first. States are snapped to the closest surface point (Embree);
/// per-vertex fields are interpolated barycentrically there.
class FeatureMap {
 public:
  /// `scene` must be built from `data.mesh`; both must outlive the map. Throws InputError (source
  /// "features") for an unknown family, a bad argument, a family whose data is missing (uv, too
  /// few eigenfunctions), sites outside a few body sizes, or a scene of another mesh.
  /// `heading_axis` (body frame) is the hop simulator's heading reference: the spin axis, or +x
  /// for a body that does not rotate (pass surface_features::heading_axis(parameters); the +z
  /// default suits only a body spinning about +z). The bearing features use the area-weighted
  /// vertex normals, the simulator its 1 m smoothed normals: the frames differ slightly, and
  /// within a few degrees of the spin axis' poles e1 may switch to the +x fallback in one and
  /// not the other.
  FeatureMap(const std::string& spec, const SurfaceData& data, const raycast::Scene& scene, const std::vector<Site>& sites = {},
             const Eigen::Vector3d& heading_axis = Eigen::Vector3d::UnitZ());
  /// The same on a body's data and scene with its heading reference; the map keeps the body alive.
  FeatureMap(const std::string& spec, std::shared_ptr<const Body> body, const std::vector<Site>& sites = {});
  ~FeatureMap();
  FeatureMap(FeatureMap&&) noexcept;
  FeatureMap& operator=(FeatureMap&&) noexcept;

  /// N × size() features of N states [m, body frame] (parallel); InputError for a non-finite state.
  [[nodiscard]] Eigen::MatrixXd evaluate(const Points3& states) const;
  /// Features at the body's vertices (what the normalization and PCA were fitted on; uv, which is
  /// per face corner, is scaled over every corner, so at vertices it may not reach 0 and 1).
  [[nodiscard]] Eigen::MatrixXd at_vertices() const;
  [[nodiscard]] Eigen::Index size() const;
  [[nodiscard]] const std::vector<std::string>& names() const;
  /// Per column (size()): the group of columns meant to be scaled together — each partition of
  /// unity (a geodesic-kernel term) is one group, numbered from 0 — or −1 for a column scaled
  /// alone (rl::FqiData::scale_group).
  [[nodiscard]] Eigen::VectorXi scale_groups() const;
  [[nodiscard]] const std::string& spec() const;

 private:
  struct Term;
  struct Impl;
  struct Builder;
  /// Heat-method distances from a vertex to every vertex (a Body's cache, or a solver of the map's own).
  using DistancesFrom = std::function<Eigen::VectorXd(std::int32_t)>;
  FeatureMap(const std::string& spec, const SurfaceData& data, const raycast::Scene& scene, const std::vector<Site>& sites,
             const Eigen::Vector3d& heading_axis, const DistancesFrom& distances_from);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hopnav::surface_features
