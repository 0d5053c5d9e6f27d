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

/// Every physical, noise and numerical parameter of the hop model, with its default and its source
/// (or marked as an assumption); docs/physics.md has the table and what each does. Angles in
/// degrees at this interface (converted inside), everything else SI. `describe` / `parse` turn it
/// into the one-line record sample and policy files carry.
struct HopOptions {
  // Launch.
  double elevation_deg = 45.0;  ///< launch direction from the local normal (Hockman & Pavone 2017: fixed 45°)
  /// Radius [m] over which area-weighted face normals are averaged into the launch normal: the
  /// rover's spikes straddle facets (assumption: a Hedgehog is about 0.3–0.5 m across).
  double normal_smoothing_m = 1.0;
  double launch_height_m = 1e-3;  ///< the rover starts and restarts this far above the facet (contact offset; numerical)
  // Control noise, drawn per hop (1σ). Assumptions of the size the reference work used (Hockman &
  // Pavone 2017 model launch errors as Gaussian; no Hedgehog flight data exist).
  double sigma_psi_deg = 5.0;        ///< heading error (assumption)
  double sigma_elevation_deg = 3.0;  ///< elevation error (assumption)
  double sigma_speed_rel = 0.05;     ///< relative speed error (assumption)
  /// Gravity-field uncertainty: GM is scaled per hop by 1 + σ·N(0, 1) (clamped to [0.5, 1.5]).
  /// Default 0.07: Itokawa's bulk density 1.95 ± 0.14 g/cm³ (Abe et al. 2006, Science 312) — Eros
  /// is known to ±1 % (Yeomans et al. 2000), Kleopatra to ±11 % (Descamps et al. 2011). Per hop,
  /// not per episode, so that the transition kernel stays Markov: the dataset samples the marginal
  /// over the uncertain field, and a policy trained on it is robust in expectation.
  double gm_sigma_rel = 0.07;
  // Contact model: impulses at a point with a randomly tilted contact normal.
  /// Normal restitution range (uniform per bounce): kinematic restitution of low-speed impacts on
  /// rocks and regolith is 0.2–0.8 (MASCOT pendulum tests, Biele et al. 2017; DEM studies,
  /// Thuillet et al. 2018).
  double restitution_normal_min = 0.3, restitution_normal_max = 0.7;
  /// Tangential velocity the contact would keep without the friction limit (uniform per bounce;
  /// spin and sliding losses): assumption, the range of e_t fitted to asteroid-regolith impact
  /// experiments and DEM (Thuillet et al. 2018 use 0.5–0.9 equivalents).
  double restitution_tangent_min = 0.5, restitution_tangent_max = 0.9;
  /// Coulomb friction coefficient μ: the tangential impulse of a bounce is at most μ times the
  /// normal one, |Δv_t| ≤ μ(1 + e_n)|v_n|, and sliding decelerates at μ N. Default 0.6 (friction
  /// angle 31°): assumption inside the 30–50° internal friction angles of lunar regolith (Carrier,
  /// Olhoeft & Mendell 1991, Lunar Sourcebook §9.1) and the ~35° angles of repose of granular slopes
  /// seen on small bodies; static and kinetic μ are taken equal.
  double friction_coefficient = 0.6;
  /// 1σ tilt of the contact normal [deg] standing for roughness below the facet scale (assumption).
  double normal_tilt_sigma_deg = 10.0;
  /// Flight restarts always leave the surface: a rebound (or launch) whose component along the
  /// facet's geometric normal is below this fraction of its speed gets the missing part added.
  double min_outward_fraction = 0.05;
  // Settling.
  /// A rebound whose normal speed (before the outward fraction) is below this stops bouncing and
  /// slides [m/s] (assumption: the Zeno limit of ever shorter bounces, 1 mm/s is a 5 mm hop on Itokawa).
  double slide_speed_m_s = 1e-3;
  /// Sliding ends when the speed relative to the surface is below this [m/s] and the rover is
  /// stable against the friction angle, on its facet or on the smoothed normal (assumption).
  double rest_speed_m_s = 1e-3;
  /// Length of one sliding step [m]; negative: a quarter of the contact mesh's median edge.
  double slide_step_m = -1.0;
  int max_slide_steps = 200000;  ///< a slide still moving after this many steps ends the hop as a timeout (slide_capped)
  int max_bounces = 60;          ///< contacts after which a hop ends as max_bounces (slides that lift off and land count)
  /// Escape: farther than this from the centre of mass [m] with positive two-body (inertial)
  /// energy ½|v + ω×r|² − U. Negative: 4 × the body's largest vertex distance.
  double escape_radius_m = -1.0;
  double max_time_s = 8.0 * 3600.0;  ///< per-hop cap (the reference work's t_max): its own outcome, timeout
  // Contact search (numerical).
  double sagitta_m = 1e-3;        ///< chords are split until the arc strays less than this from them
  double contact_tolerance_m = 1e-3;  ///< contacts are localized on the arc to sub-chords this short
  /// Integrator tolerances: relative, and absolute for positions [m] and velocities [m/s].
  double relative_tolerance = 1e-9;
  double position_tolerance_m = 1e-6;
  double velocity_tolerance_m_s = 1e-9;
  bool record_path = false;  ///< keep every accepted step (for pictures)
  bool track_jacobi = false; ///< measure the Jacobi drift over each free-flight arc (extra potential calls)
  /// Debug hook: the minimum signed distance (double precision) of every accepted free-flight arc
  /// up to its contact — bracketed by 16 samples of the dense output, then found by golden-section
  /// search — and of every rest point, kept in HopResult::deepest_m. Slides stay on the facets.
  bool check_arcs = false;
};

/// The physics of `o` (everything but the debug and recording switches) as one line
/// "key=value;…" with round-trip precision: what sample and policy files record.
std::string describe(const HopOptions& o);
/// The inverse of describe; throws InputError(`source`, …) naming the first bad or missing key. A key
/// given twice takes its last value (PhysicsOptions appends a command line's values to a record).
HopOptions parse_hop_options(const std::string& text, const std::string& source);

/// How a hop ended. Only `settled` is at rest; `timeout` (still moving at the per-hop cap) and
/// `max_bounces` are their own outcomes, not failures: rl continues from where the rover is.
enum class HopOutcome { settled = 0, escaped = 1, timeout = 2, max_bounces = 3 };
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
  /// Final state. settled: where it rests; timeout and max_bounces: the rest state nearest the last
  /// position (where the MDP continues); escaped: the last position, facet −1.
  RestPoint rest;
  double time_s = 0.0;      ///< launch to rest (or to escape/timeout)
  int bounces = 0;
  double slide_m = 0.0;     ///< path length slid on the surface [m]
  double slide_time_s = 0.0;
  int slides = 0;           ///< sliding phases (a slide can lift off at a convex edge)
  bool slide_capped = false;  ///< a slide still moving at max_slide_steps (the hop is then a timeout)
  double gm_scale = 1.0;    ///< the GM factor this hop flew
  double deepest_m = 0.0;   ///< with check_arcs: most negative signed distance seen (0 when never inside)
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
  /// The sliding step in use [m] (HopOptions::slide_step_m, or its mesh-relative default).
  [[nodiscard]] double slide_step() const { return slide_step_; }

 private:
  std::shared_ptr<const raycast::Scene> scene_;
  std::unique_ptr<raycast::ClearanceGrid> clearance_;
  const GravityField* field_;
  Rotation rotation_;
  HopOptions options_;
  Points3 vertex_normals_;  // smoothed, unit
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  double escape_radius_ = 0.0;
  double slide_step_ = 0.0;
};

/// `runs` noisy hops from `start` with the same command (heading ψ [deg], speed [m/s]), hop k from
/// the stream (seed, k), in parallel: the same results for any thread count.
std::vector<HopResult> hop_many(const HopSimulator& sim, const RestPoint& start, double psi_deg, double speed_m_s, std::uint64_t seed,
                                std::size_t runs);

/// Area-weighted vertex normals averaged over faces within `radius_m` of each vertex (unit).
Points3 smoothed_vertex_normals(const mesh::TriMesh& mesh, const raycast::Scene& scene, double radius_m);

}  // namespace hopnav::dynamics
