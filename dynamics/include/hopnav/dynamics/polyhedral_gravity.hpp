#pragma once
/// Exact gravity of a constant-density polyhedron (Werner & Scheeres 1997).
#include "hopnav/core/matrix_types.hpp"
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::dynamics {

namespace detail {
struct KernelData;
}

/// Everything the polyhedral model gives at one point (body frame, SI).
struct GravitySample {
  double potential = 0.0;                               ///< U [m²/s²], > 0
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< g = ∇U [m/s²]
  Eigen::Matrix3d gradient = Eigen::Matrix3d::Zero();      ///< ∇∇U [1/s²]
  /// ∇²U = −Gρ Σ ω_f [1/s²]: −4πGρ inside, −2πGρ on a face, 0 outside.
  double laplacian = 0.0;
};

/// Kept for one release: every module now names n×3 rows hopnav::Points3 (core/matrix_types.hpp).
using PointRows [[deprecated("use hopnav::Points3")]] = Points3;

/// Werner–Scheeres polyhedral gravity. Edge dyads E_e and face normals are computed once; each
/// evaluation visits every vertex, edge and face with flat arrays (structure of arrays). Points on
/// faces, edges and vertices give finite, correct (limit) values. Thread-safe for concurrent
/// evaluation.
class PolyhedralGravity final : public GravityField {
 public:
  /// `mesh`: closed, manifold, outward (metres); `density` [kg/m³]; `G` [m³ kg⁻¹ s⁻²]. Throws
  /// InputError when the mesh is not a closed manifold or density/G is not positive.
  PolyhedralGravity(const mesh::TriMesh& mesh, double density, double G = kGravitationalConstant);

  void potential_acceleration(const Eigen::Vector3d& x, double& potential,
                              Eigen::Vector3d& acceleration) const override;
  /// U, g, gradient tensor and Laplacian at x [m].
  [[nodiscard]] GravitySample evaluate(const Eigen::Vector3d& x) const;
  /// evaluate() at `count` points [m] into `out` (serial; the same values bit for bit). Faster per
  /// point for a few dozen points at once: the face and edge arrays are read block by block for
  /// all of them instead of once per point.
  void evaluate_many(const Eigen::Vector3d* points, std::size_t count, GravitySample* out) const;
  /// Σ_f ω_f [sr] at x: 4π inside, 2π on a face, 0 outside (the solid-angle inside test).
  [[nodiscard]] double solid_angle(const Eigen::Vector3d& x) const;
  /// True when x lies inside the body (solid angle above 2π).
  [[nodiscard]] bool inside(const Eigen::Vector3d& x) const { return solid_angle(x) > 6.283185307179586; }

  /// Batch evaluation over rows of `points` (parallel, TBB). Outputs are resized; `laplacian`
  /// may be null.
  void evaluate_batch(const Eigen::Ref<const Points3>& points, Eigen::VectorXd& potential, Points3& acceleration,
                      Eigen::VectorXd* laplacian = nullptr) const;

  /// The part of U contributed by the listed faces, U_f = ½Gρ h_f Φ_f (divergence theorem: h_f the
  /// height of the face plane above x, Φ_f the single-layer potential of the face), and its exact
  /// gradient. Summed over all faces these give U and g; each U_f is smooth away from its own face,
  /// which is what the cached field uses to split near and far parts. Units as potential_acceleration.
  /// Gathers the faces on each call: for many points near one set of faces use face_patch().
  void face_potentials(const Eigen::Vector3d& x, const std::int32_t* faces, std::size_t count, double& potential,
                       Eigen::Vector3d& gradient) const;

  /// The listed faces gathered into flat arrays for many face_potentials() calls at nearby points
  /// (the cached field's fitted cells evaluate one patch at hundreds of samples). Opaque: only
  /// this class reads its values.
  struct FacePatch {
    std::size_t faces = 0;       ///< padded count (a multiple of 8)
    std::vector<double> values;  ///< 24 arrays of `faces` values each
  };
  [[nodiscard]] FacePatch face_patch(const std::int32_t* faces, std::size_t count) const;
  /// face_potentials() of the patch's faces at x [m] (eight faces per step where the CPU has
  /// AVX-512, else one by one; the two agree to rounding).
  void face_potentials(const Eigen::Vector3d& x, const FacePatch& patch, double& potential,
                       Eigen::Vector3d& gradient) const;

  [[nodiscard]] double density() const { return density_; }
  [[nodiscard]] double gravitational_constant() const { return G_; }
  [[nodiscard]] double volume() const { return volume_; }            ///< [m³]
  [[nodiscard]] double mass() const { return density_ * volume_; }   ///< [kg]
  [[nodiscard]] double gm() const { return G_ * mass(); }            ///< [m³/s²]
  [[nodiscard]] const Eigen::Vector3d& centroid() const { return centroid_; }  ///< [m]
  [[nodiscard]] std::size_t num_faces() const { return face_v_[0].size(); }
  [[nodiscard]] std::size_t num_edges() const { return num_edges_; }
  [[nodiscard]] const mesh::TriMesh& mesh() const { return mesh_; }
  /// The kernel that runs: "avx512" on CPUs with AVX-512F, "avx2" on CPUs with AVX2 and FMA, else
  /// "scalar"; the environment may ask for a narrower one (HOPNAV_KERNEL=scalar|avx2, or the older
  /// HOPNAV_SCALAR_KERNEL=1). Chosen once per process.
  [[nodiscard]] static const char* kernel_name();

 private:
  template <bool kGradient>
  void accumulate(const Eigen::Vector3d& x, double& potential, Eigen::Vector3d& acceleration,
                  Eigen::Matrix3d* gradient, double* omega_sum) const;

  mesh::TriMesh mesh_;
  double density_;
  double G_;
  double volume_ = 0.0;
  Eigen::Vector3d centroid_ = Eigen::Vector3d::Zero();
  // Vertices (SoA).
  std::vector<double> vx_, vy_, vz_;
  // Faces: vertex indices and unit outward normals.
  std::vector<std::int32_t> face_v_[3];
  std::vector<double> nx_, ny_, nz_;
  // Per face and edge k (vertex k → k+1): the unit outward edge normal in the face plane.
  std::vector<Eigen::Matrix3d> edge_normals_;
  std::size_t num_edges_ = 0;
  std::shared_ptr<const detail::KernelData> kernel_;  // face-major arrays for the full sums
};

}  // namespace hopnav::dynamics
