#pragma once
/// Monte Carlo hop datasets: (state, action) → outcome samples for fitted Q-iteration.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/surface_features/surface_data.hpp"

namespace hopnav::surface_features {
class Body;
}

namespace hopnav::rl {

/// The discrete actions: `headings` directions ψ = 360° k / headings from the launch frame's
/// reference direction, times `speeds` speeds evenly spaced in [v_min, v_max] [m/s].
/// Action a = heading + headings × speed index.
struct ActionGrid {
  int headings = 8;
  int speeds = 10;
  double v_min_m_s = 0.0;
  double v_max_m_s = 0.0;
  [[nodiscard]] int size() const { return headings * speeds; }
  [[nodiscard]] double psi_deg(int a) const { return 360.0 * (a % headings) / headings; }
  [[nodiscard]] double speed_m_s(int a) const {
    return speeds == 1 ? v_max_m_s : v_min_m_s + (v_max_m_s - v_min_m_s) * (a / headings) / (speeds - 1);
  }
};

/// The action grid a file declares, checked before use: 1-360 headings, 1-1000 speeds (the CLI's
/// own limits), 0 ≤ v_min ≤ v_max finite [m/s]. Throws InputError naming `file` otherwise.
ActionGrid checked_action_grid(std::int64_t headings, std::int64_t speeds, double v_min_m_s, double v_max_m_s, const std::string& file);

/// Speeds from 5 % to 80 % of the body's mean surface escape speed √(2 U_eff) (from the vertex
/// geopotential): slow hops that stay local up to fast ones that cross the body.
ActionGrid default_action_grid(const surface_features::SurfaceData& data, int headings = 8, int speeds = 10);

/// A ball of the surface whose start-state density is multiplied by `weight` (0 excludes it).
struct RegionWeight {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< [m, body frame]
  double radius_m = 1.0;
  double weight = 1.0;
};

/// Balls of radius radii_m[k] around centres[k] [m, body frame] (a scenario's start) whose weights
/// give each `share` of the start-state density (balls by face centroid, as SampleOptions::regions
/// are applied), computed for area-uniform starts (with flat_bias_deg or other regions the shares
/// are approximate): the decisions a policy is judged on rest on data drawn there, not only on
/// the neighbours a uniform dataset has. A centre inside an earlier ball is left out (that one
/// focuses it); balls that overlap otherwise weight their overlap twice (approximate shares);
/// one that already holds `share` stays at weight 1; one that holds no face centroid is left
/// out. share ≥ 0 with share × balls < 1 (InputError otherwise); 0 gives none.
std::vector<RegionWeight> focus_regions(const mesh::TriMesh& mesh, const std::vector<Eigen::Vector3d>& centres,
                                        const std::vector<double>& radii_m, double share);

struct Scenario;
/// Where the scenario overload of focus_regions puts its balls.
enum class FocusSites {
  starts,           ///< at each scenario's start only (0.11's rule)
  starts_and_goals  ///< at each start and at each goal (since 0.12): a policy is judged on how it finishes too
};
/// focus_regions at the scenarios' starts (the validation rollouts' "near the start",
/// TrainOptions::validation_runs) and, with FocusSites::starts_and_goals, at each of their goals:
/// each ball of 3 times the scenario's first goal radius; scenarios without a goal are skipped.
/// Goal balls: measured on a generated body (docs/learning.md "Focused data at the goals") the
/// area just past a goal, which a uniform dataset samples thinly, was where a policy that had
/// overshot the goal hopped back and forth until the horizon.
std::vector<RegionWeight> focus_regions(const mesh::TriMesh& mesh, const std::vector<Scenario>& scenarios, double share,
                                        FocusSites sites = FocusSites::starts_and_goals);
/// "starts" or "starts+goals" (the CLI's and the Python module's spelling).
[[nodiscard]] const char* focus_sites_name(FocusSites sites);
/// The inverse of focus_sites_name; InputError (source "focus sites") for any other text.
[[nodiscard]] FocusSites parse_focus_sites(const std::string& text);

struct SampleOptions {
  std::int64_t count = 0;
  std::uint64_t seed = 1;
  std::int64_t chunk = 4096;  ///< samples per chunk: the unit of parallel work, of saving and of resuming
  /// Start states are area-uniform over the surface, times exp(−slope / flat_bias_deg) when this
  /// is positive: the reference work drew rest states where rovers come to rest, on gentle ground.
  double flat_bias_deg = 0.0;
  /// Region weights, applied to faces whose centroid lies in the ball (several multiply).
  std::vector<RegionWeight> regions;
  /// Distributed runs: with ranks > 1 this process simulates (and, resuming, keeps) only the chunks
  /// k with k % ranks == rank, never clears the chunk folder and never merges; afterwards one run
  /// with ranks = 1 and resume merges the complete set.
  int rank = 0;
  int ranks = 1;
};

/// Samples as structure of arrays, one row per sample; contacts flattened with offsets.
struct HopSamples {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> start, end;  ///< [m], body frame
  Eigen::VectorXi start_facet, end_facet, action, bounces;
  Eigen::VectorXd psi_deg, speed_m_s, time_s;  ///< as flown (with control noise)
  /// dynamics::HopOutcome: 0 settled, 1 escaped, 2 timeout (still moving at the per-hop cap), 3 max_bounces.
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> outcome;
  Eigen::VectorXd slide_m;  ///< path length slid on the surface [m]
  std::vector<std::int64_t> contact_offsets;  ///< size rows + 1: contacts of sample i are [o_i, o_{i+1})
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> contacts;
  [[nodiscard]] Eigen::Index rows() const { return start.rows(); }
  /// Sizes every per-sample column to `samples` rows and the contacts to `contacts` rows (offsets
  /// are left for the caller to fill).
  void resize(Eigen::Index samples, Eigen::Index contact_rows);
};

/// Draws start states and actions and flies hops first .. first + count − 1 (parallel). Sample i
/// is a pure function of (seed, i): the same whatever the threads or chunking.
HopSamples simulate_samples(const dynamics::HopSimulator& sim, const surface_features::SurfaceData& data, const ActionGrid& grid,
                            const SampleOptions& options, std::int64_t first, std::int64_t count);

/// Progress: samples done, total.
using SampleProgress = std::function<void(std::int64_t, std::int64_t)>;

/// The whole run: chunks are written atomically into `out` + ".parts/" as they finish (a crash or
/// kill keeps every finished chunk); with `resume` the chunks already there are kept, else the
/// folder is cleared; when all are done they are merged into `out` (atomically) and the folder
/// removed. `attributes` go onto the output file's root. Returns true when it merged (false for a
/// rank that did its share of a distributed run).
bool run_sampling(const dynamics::HopSimulator& sim, const surface_features::SurfaceData& data, const ActionGrid& grid,
                  const SampleOptions& options, const std::filesystem::path& out, bool resume,
                  const std::vector<std::pair<std::string, std::string>>& attributes, const SampleProgress& progress = {});

/// The root attributes a sample file records (run_sampling's `attributes`): the body file
/// `body_file` and the body's physics, the gravity model in use, and every hop parameter of `sim`
/// (%.17g), so that a dataset documents how it was made.
std::vector<std::pair<std::string, std::string>> sample_attributes(const surface_features::Body& body, const std::string& body_file,
                                                                   const dynamics::HopSimulator& sim);

/// Reads a sample file written by run_sampling (InputError naming the file when it is not one).
HopSamples read_samples(const std::filesystem::path& path);

/// How a sample file was made (its root attributes).
struct SampleFileInfo {
  ActionGrid grid;
  std::uint64_t seed = 0;
  std::int64_t count = 0;
  std::string body_digest;  ///< mesh_digest of the body's mesh
  std::string body_physics;  ///< surface_features::body_physics of the body it was flown on (empty when not recorded)
  std::string hop_physics;   ///< dynamics::describe of the hop options it was flown with (checked on reading)
};

/// Throws InputError(file) unless every action lies in `grid` and every outcome is 0–3.
void validate_samples(const HopSamples& samples, const ActionGrid& grid, const std::string& file);
SampleFileInfo read_sample_info(const std::filesystem::path& path);

}  // namespace hopnav::rl
