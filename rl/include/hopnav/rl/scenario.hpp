#pragma once
/// Scenarios: where the rover starts, where it must go, what it must avoid, and how to learn it.
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hopnav/rl/fqi.hpp"
#include "hopnav/surface_features/feature_map.hpp"

namespace hopnav::rl {

/// One scenario, SI inside. TOML layout in docs/learning.md (keys carry their units: _m, _hours).
struct Scenario {
  std::string name;
  std::string description;
  std::string file;   ///< the TOML file it came from
  /// File name of the shape model the sites were chosen on (empty: any); a body file made from
  /// another shape is refused.
  std::string shape;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  ///< [m, body frame], snapped to the surface
  std::vector<surface_features::Site> goals, hazards;  ///< balls [m, body frame]
  double t_max_s = 8.0 * 3600.0;     ///< reward −t/t_max per hop
  /// λ: a hop that ends in a hazard earns −λ (the MDP's −1 at λ = 1) — the Lagrange multiplier of
  /// the hazard constraint below (docs/learning.md, "Risk").
  double hazard_penalty = 1.0;
  /// > 0: `hopnav train` bounds P(hazard) from the start: it retrains the selected candidate at
  /// hazard_penalties (ascending until a candidate meets the bound; risk_healthy_success below) and
  /// keeps the fastest (mean time to goal, failures at the horizon) whose upper 95 % bound over
  /// risk_validation_runs validation rollouts from the start is ≤ this.
  double max_hazard = 0.0;
  std::vector<double> hazard_penalties = {1.0, 2.0, 4.0, 8.0, 16.0, 32.0};
  /// Constraint tightening in the risk search: besides the hazards as they are (0), the selected
  /// candidate is retrained at each penalty on labels with every hazard's radius grown by this
  /// fraction of itself (a hop touching the grown ball counts as a hazard), so that its risk
  /// estimate errs on the safe side where the data are too thin to see a 1 % risk per action.
  std::vector<double> hazard_margins = {0.0, 0.5};
  int risk_validation_runs = 2000;
  /// Room for a test (since 0.16): a candidate keeps the bound only where its validation and
  /// confirmation runs pooled have an upper 95 % bound ≤ demonstrable_rate(max_hazard, this), the
  /// rate at which a test of this many runs shows the bound in half of such tests; 0: off (each
  /// stream's bound ≤ max_hazard suffices, as before 0.16).
  int risk_test_runs = 2000;
  /// The risk search's stops (docs/learning.md, "Risk"): a candidate "arrives" when its
  /// validation success is ≥ risk_healthy_success × the risk-neutral policy's. Each method and
  /// margin ascends hazard_penalties until a candidate meets the bound and arrives; after one that
  /// does not arrive it bisects risk_bisections times (geometric means of λ) toward the last that did.
  double risk_healthy_success = 0.9;
  int risk_bisections = 2;
  /// The risk search's retrains (since 0.17) start from the base candidate's θ and run at most
  /// this many iterations (its own cap if lower): λ changes the reward of hops into a hazard only,
  /// and a few dozen backups carry that change along episodes of a few hops, so a retrain need
  /// not start again from the goal-radial value and its full cap (a robust retrain from scratch
  /// cost ~33 s of Itokawa's 500k-hop trains). 0: retrain from scratch, as before 0.17.
  int risk_retrain_iterations = 25;
  double horizon_s = 24.0 * 3600.0;  ///< evaluation horizon
  double gamma = 0.99;
  int headings = 8, speeds = 10;     ///< the action grid (speeds from the body, see default_action_grid)
  /// Grid speeds below min_speed_fraction × the grid's top speed (itself 80 % of the body's mean
  /// surface escape speed) are left out of learning and of the learned policy; min_speed_m_s > 0
  /// overrides it with an absolute speed [m/s]. The slowest hops move the rover a few metres for
  /// a few minutes: their Q is a near copy of the state's own value, and wherever the fit
  /// overestimates that value a greedy policy keeps choosing them and stalls (seen on Itokawa:
  /// up to 16 % of runs timed out). 0.2 leaves out the two slowest of the default ten speeds.
  double min_speed_fraction = 0.2;
  double min_speed_m_s = 0.0;
  /// Regularization values `hopnav train` selects among by validation rollouts (FqiOptions::ridge,
  /// relative to unit feature variance); empty: just fqi.ridge.
  std::vector<double> ridge_candidates = {1e-2, 3e-2, 1e-1};
  /// Above this many transitions the linear candidates (every feature set × linear learner and
  /// ridge) are screened by successive halving on nested random subsamples of the rows, and only
  /// the last one left is trained on all of them (docs/learning.md "Selection"); 0: every
  /// candidate on all rows. A cap on the selection's time (issue 19: ≤ 5 min at 500k hops);
  /// the default leaves the demo's 300k hops (~240k transitions) unscreened.
  int selection_transitions = 250000;
  /// The selection's plateau check (since 0.13; issue 19's "no cliffs"): a candidate that would
  /// win is retrained at its ridge ÷ and × this factor (10^0.5: a decade around it) on the same
  /// rows and validated on the same streams, and it competes with the Wilson lower bound of the
  /// three fits' validation runs pooled (or its own, where lower); 0: off. A value at a cliff's
  /// edge then loses to one on a plateau.
  double selection_plateau = 3.1622776601683795;
  /// Also try the plain learner (the reference work's FQI: min–max features, one ridge on every
  /// parameter, no pooling, no cross-fitting) at plain_ridge, once per feature set: selection by
  /// validation chooses the learner too. Not tried when train is given its ridges.
  bool plain_candidate = true;
  double plain_ridge = 1e-2;
  /// Also try LSPI (an ablation: policy iteration with LSTDQ on the same data and features) once
  /// per feature set, at lspi_ridge, for at most lspi_iterations policy iterations, stopping when
  /// fewer than lspi_tolerance of the sampled next states change their greedy action.
  /// Also try the kernel averager (FqiOptions::Method::averager) on kernel_features, at
  /// kernel_ridge (its pseudo-sample weight toward the mean over actions). On by default since
  /// 0.6.1: on a generated body's hazard scenario with a hazard between a close start and the goal
  /// every linear candidate validated at 2–33 % (the chosen one 0 % on test, heuristic 51 %), the
  /// averager at 98 % (99.5 % on test); validation rejects it where it fails (Eros uphill).
  /// One averager candidate per kernel_features spec (a TOML string or array): since 0.9 both the
  /// uniform 256 centres (0.7's) and 512 refined 4 × near the sites (0.8's), because neither wins
  /// everywhere (docs/learning.md, "The kernel averager").
  bool kernel_candidate = true;
  std::vector<std::string> kernel_features = {"geodesic-kernel:256", "geodesic-kernel:512:4"};
  double kernel_ridge = 0.1;
  bool lspi_candidate = false;
  double lspi_ridge = 1e-2;
  int lspi_iterations = 20;
  double lspi_tolerance = 1e-3;
  /// The time maps' model (docs/learning.md "Time maps"): "rollouts" selects among Monte Carlo
  /// fits at time_ridges (time_model_from_rollouts, time_rollouts episodes from facets drawn by
  /// area) and fitted Q evaluation at time_ridge (fit_time_to_end) by held-out rollouts; "fqe"
  /// takes FQE alone (no simulation, but its fit errors compound over the hops).
  std::string time_model = "rollouts";
  int time_rollouts = 4000;
  std::vector<double> time_ridges = {1e-4, 1e-3, 1e-2};
  double time_ridge = 1e-3;
  /// The rollout model's surface-local correction (TimeModelOptions): kernel widths as fractions
  /// of the volume-equivalent radius and shrinkages in pseudo-samples, chosen on held-out rollouts.
  std::vector<double> time_correction_bandwidths = {0.015, 0.03, 0.06, 0.12};
  std::vector<double> time_correction_shrinkages = {0.25, 1.0, 4.0};
  std::string features = "geodesic-sites+laplacian:16+slope+geopotential";
  /// Candidate feature specs for selection by validation rollouts (empty: just `features`).
  std::vector<std::string> feature_candidates;
  FqiOptions fqi;

  /// The feature map's sites: goals, then hazards.
  [[nodiscard]] std::vector<surface_features::Site> sites() const;
};

/// Reads scenario `name` from a TOML file; "FILE:NAME" in `reference` selects it, a plain FILE is
/// allowed when the file holds exactly one scenario. Every key of [defaults] may be overridden
/// in a scenario's own table. Throws InputError naming the file (and line, for syntax errors) for
/// a missing file, bad TOML, an unknown key, a missing or bad value, or an unknown scenario.
Scenario load_scenario(const std::string& reference);

/// The scenarios a file defines, in file order.
std::vector<std::string> scenario_names(const std::filesystem::path& file);

/// Throws InputError unless the body made from `body_source` (its shape file path) is the one the
/// scenario was written for.
void check_scenario_body(const Scenario& scenario, const std::string& body_source);

}  // namespace hopnav::rl
