#pragma once
/// One hop of a hopping rover, from rest to rest: launch, ballistic flight in the rotating frame,
/// contact against the full-resolution terrain (Embree), uncertain bounces, settling.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/dynamics/integrator.hpp"
#include "hopnav/dynamics/rotation.hpp"
#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::raycast {
class Scene;
class ClearanceGrid;
}

namespace hopnav::dynamics {

/// Every parameter of the hop model, with its default and where it comes from. Angles in degrees
/// at this interface (converted inside), everything else SI.
struct HopOptions {
  // Launch.
  double elevation_deg = 45.0;  ///< launch direction from the local normal (Hockman & Pavone 2017: fixed 45°)
  /// Radius [m] over which area-weighted face normals are averaged into the launch normal: the
  /// rover's spikes straddle facets (a Hedgehog is about 0.3–0.5 m across).
  double normal_smoothing_m = 1.0;
  double launch_height_m = 1e-3;  ///< the rover starts and restarts this far above the facet (contact offset)
  // Control noise, drawn per hop (1σ).
  double sigma_psi_deg = 5.0;        ///< heading error
  double sigma_elevation_deg = 3.0;  ///< elevation error
  double sigma_speed_rel = 0.05;     ///< relative speed error
  // Bounce model (point-mass restitution; each coefficient uniform in its range per bounce).
  /// Normal restitution range: kinematic restitution of low-speed impacts on rocks and regolith is
  /// 0.2–0.8 (MASCOT pendulum tests, Biele et al. 2017; DEM studies, Thuillet et al. 2018).
  double restitution_normal_min = 0.3, restitution_normal_max = 0.7;
  /// Tangential velocity retained per bounce (friction and spin losses).
  double restitution_tangent_min = 0.5, restitution_tangent_max = 0.9;
  /// 1σ tilt of the contact normal [deg] standing for roughness below the facet scale.
  double normal_tilt_sigma_deg = 10.0;
  /// Rebounds (and launches) always leave the surface: one whose component along the facet's
  /// geometric normal is below this fraction of its speed gets the missing normal component added.
  double min_outward_fraction = 0.05;
  // Settling, escape, timeout.
  double rest_speed_m_s = 1e-3;  ///< rebound normal speed below which the rover comes to rest
  int max_bounces = 60;          ///< rest after this many bounces
  /// Escape: farther than this from the centre of mass [m] with positive two-body (inertial)
  /// energy ½|v + ω×r|² − U. Negative: 4 × the body's largest vertex distance.
  double escape_radius_m = -1.0;
  double max_time_s = 8.0 * 3600.0;  ///< timeout (the reference work's t_max)
  // Contact search.
  double sagitta_m = 1e-3;        ///< chords are split until the arc strays less than this from them
  double contact_tolerance_m = 1e-3;  ///< contacts are localized on the arc to sub-chords this short
  /// Integrator tolerances: relative, and absolute for positions [m] and velocities [m/s].
  double relative_tolerance = 1e-9;
  double position_tolerance_m = 1e-6;
  double velocity_tolerance_m_s = 1e-9;
  bool record_path = false;  ///< keep every accepted step (for pictures)
  bool track_jacobi = false; ///< measure the Jacobi drift over each free-flight arc (extra potential calls)
};

enum class HopOutcome { settled, escaped, timeout };
const char* to_string(HopOutcome outcome);

/// A resting state on the surface.
struct RestPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< launch_height_m above the facet [m]
  Eigen::Vector3d surface = Eigen::Vector3d::Zero();   ///< on the facet [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< smoothed launch normal (unit)
  std::int32_t facet = -1;
};

/// The local launch frame at a rest point: normal n, reference e1 (the spin axis projected onto the
/// tangent plane; where that degenerates — a pole, or no rotation — the body +x axis projected,
/// then +y) and e2 = n × e1. Heading ψ turns from e1 toward e2 (right-handed about n).
struct LaunchFrame {
  Eigen::Vector3d normal, e1, e2;
};

/// The launch frame at a surface point with unit outward `normal` (body frame): e1, the heading
/// reference, is `reference` projected on the tangent plane — or +x, then +y, where that
/// projection is shorter than 1e-3 — normalized; e2 = normal × e1. Headings ψ are measured from e1
/// toward e2. The one rule for the simulator (reference: the spin axis, +x without rotation) and
/// the bearing features; each passes its own normal.
LaunchFrame launch_frame(const Eigen::Vector3d& normal, const Eigen::Vector3d& reference);

struct HopResult {
  HopOutcome outcome = HopOutcome::timeout;
  RestPoint rest;           ///< final state (for escape/timeout: the last position, facet −1)
  double time_s = 0.0;      ///< launch to rest (or to escape/timeout)
  int bounces = 0;
  double psi_deg = 0.0, elevation_deg = 0.0, speed_m_s = 0.0;  ///< as flown (with noise)
  /// Every contact point in order [m] and its facet.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> contacts;
  std::vector<std::int32_t> contact_facets;
  std::vector<double> contact_times;  ///< [s] since launch
  /// Normal speed into the facet just before each bounce, −v·n [m/s] (rotating frame): positive
  /// for a contact approached from outside.
  std::vector<double> impact_speeds;
  /// With record_path: rows (t [s], x, y, z [m]).
  Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> path;
  long integration_steps = 0;
  long segment_queries = 0;
  long clear_steps = 0;  ///< steps the clearance grid proved clear of the terrain (no segment query)
  double max_jacobi_drift = 0.0;  ///< with track_jacobi: largest relative drift over one arc
};

/// The hop simulator over a contact mesh. Holds the contact BVH and the smoothed normals; the
/// gravity field (cached or exact) and the rotation are referenced, and must outlive it. hop() is
/// const and thread-safe; a hop is a pure function of (start, action, seed, index).
class HopSimulator {
 public:
  HopSimulator(const mesh::TriMesh& contact, const GravityField& field, const Rotation& rotation,
               const HopOptions& options = {});
  /// The same over an existing scene of the contact mesh, shared rather than built again.
  HopSimulator(std::shared_ptr<const raycast::Scene> contact, const GravityField& field, const Rotation& rotation,
               const HopOptions& options = {});
  ~HopSimulator();
  HopSimulator(HopSimulator&&) noexcept;
  HopSimulator& operator=(HopSimulator&&) = delete;
  HopSimulator(const HopSimulator&) = delete;
  HopSimulator& operator=(const HopSimulator&) = delete;

  /// The rest state nearest to any point near the surface (snapped to the closest facet).
  [[nodiscard]] RestPoint rest_point_near(const Eigen::Vector3d& p) const;
  [[nodiscard]] LaunchFrame launch_frame(const RestPoint& rest) const;
  /// Launch velocity [m/s] (rotating frame) for heading ψ [deg], elevation [deg] and speed [m/s].
  [[nodiscard]] Eigen::Vector3d launch_velocity(const RestPoint& rest, double psi_deg, double elevation_deg,
                                                double speed) const;
  /// One noisy hop from `start` with commanded heading ψ [deg] and speed [m/s]; randomness from
  /// the stream (seed, index).
  [[nodiscard]] HopResult hop(const RestPoint& start, double psi_deg, double speed, std::uint64_t seed,
                              std::uint64_t index) const;
  /// The same without control noise, from a given launch velocity (rotating frame).
  [[nodiscard]] HopResult fly(const RestPoint& start, const Eigen::Vector3d& launch_velocity, std::uint64_t seed,
                              std::uint64_t index) const;

  [[nodiscard]] const HopOptions& options() const { return options_; }
  [[nodiscard]] const raycast::Scene& scene() const;
  [[nodiscard]] const raycast::ClearanceGrid& clearance() const { return *clearance_; }
  [[nodiscard]] const Rotation& rotation() const { return rotation_; }
  [[nodiscard]] const GravityField& field() const { return *field_; }
  [[nodiscard]] double escape_radius() const { return escape_radius_; }
  [[nodiscard]] const Eigen::Vector3d& centre() const { return centre_; }

 private:
  std::shared_ptr<const raycast::Scene> scene_;
  std::unique_ptr<raycast::ClearanceGrid> clearance_;
  const GravityField* field_;
  Rotation rotation_;
  HopOptions options_;
  Points3 vertex_normals_;  // smoothed, unit
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  double escape_radius_ = 0.0;
};

/// `runs` noisy hops from `start` with the same command (heading ψ [deg], speed [m/s]), hop k from
/// the stream (seed, k), in parallel: the same results for any thread count.
std::vector<HopResult> hop_many(const HopSimulator& sim, const RestPoint& start, double psi_deg, double speed_m_s, std::uint64_t seed,
                                std::size_t runs);

/// Area-weighted vertex normals averaged over faces within `radius_m` of each vertex (unit).
Points3 smoothed_vertex_normals(const mesh::TriMesh& mesh, const raycast::Scene& scene, double radius_m);

}  // namespace hopnav::dynamics
