#pragma once
/// The policy file `hopnav train` writes (HDF5; layout in docs/formats.md): the learned
/// parameters, how they were made, their training history and the per-facet onboard table.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "hopnav/rl/fqi.hpp"
#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/policy.hpp"
#include "hopnav/rl/risk.hpp"
#include "hopnav/surface_features/feature_map.hpp"

namespace hopnav::rl {

/// One candidate (feature set, regularization) tried during selection, with its validation
/// rollouts (docs/learning.md, "Selection").
struct FeatureCandidate {
  std::string spec;
  int features = 0;
  int iterations = 0;
  double train_residual = 0.0, holdout_residual = 0.0;  ///< at the last iteration
  std::string learner = "robust";  ///< "robust" (docs/learning.md) or "plain" (the reference work's FQI)
  double ridge = 0.0;
  int validation_runs = 0;  ///< 0: not validated (selection by held-out residual)
  double validation_success = 0.0, validation_success_lo = 0.0;  ///< fraction and its Wilson 95 % lower bound
  double validation_mean_time_h = 0.0;  ///< of the successful validation runs (NaN: none)
  double start_value = 0.0;             ///< max_a Q at the scenario start (not floored at 0)
  /// The transitions it was trained on: all of them, or a screening round's subsample
  /// (Scenario::selection_transitions); 0 in files written before 0.10 (all).
  std::int64_t transitions = 0;
  /// The plateau check (Scenario::selection_plateau; since 0.13): the Wilson lower bound of the
  /// validation runs of this candidate and its retrains at ridge ÷ and × the factor pooled (its
  /// own where lower), which is what it competed with; NaN: not checked (it never came to lead
  /// the selection, or files before 0.13).
  double plateau_lo = std::numeric_limits<double>::quiet_NaN();
  /// ≥ 0: this candidate is a plateau retrain of candidate number `neighbour_of` of the list (it
  /// never competes itself); −1: a candidate of the selection — since 0.14 also a retrain the
  /// walk into a plateau promoted, listed again after its retrain record (the same fit).
  int neighbour_of = -1;
};

struct PolicyFile {
  std::string scenario, scenario_file, body_digest, samples_file;
  std::string body_physics;                  ///< surface_features::body_physics of the body it was trained on
  std::string hop_physics;                   ///< dynamics::describe of the hop options its samples were flown with
  std::string features;                      ///< the feature spec chosen
  std::vector<std::string> feature_names;
  std::vector<surface_features::Site> sites;  ///< the feature map's sites (goals, then hazards)
  std::uint64_t sample_seed = 0;
  std::int64_t transitions = 0;
  ActionGrid grid;
  double gamma = 0.99, t_max_s = 0.0;
  Eigen::MatrixXd theta;                     ///< F × A
  /// F × A [s]: the time model (fit_time_to_end): the expected time until the episode ends from
  /// s is φ(s)ᵀ time_theta.col(π(s)), clamped to [0, horizon_s].
  Eigen::MatrixXd time_theta;
  /// Added to the time model at a rest point (docs/learning.md "Time maps"); empty: none.
  TimeCorrection time_correction;
  std::string time_model;                    ///< how time_theta was made: "rollouts" or "fqe"
  double horizon_s = 0.0;                    ///< the scenario's episode horizon [s]
  double start_time_s = 0.0;                 ///< the time model at the scenario start [s]
  FqiOptions fqi;
  std::vector<FqiIteration> history;
  std::vector<double> start_value;           ///< V(start) after each iteration (convergence data)
  /// θ after the iterations listed (0: the start), for pictures of the value converging.
  std::vector<int> snapshot_iterations;
  std::vector<Eigen::MatrixXd> snapshots;
  bool converged = false;
  std::vector<FeatureCandidate> candidates;  ///< selection, in the order tried
  /// The risk bound on P(hazard) from the start it was trained for (0: none), the hazard penalty λ
  /// of its rewards (chosen by the Lagrangian search under a bound), whether a λ tried met the
  /// bound on validation, and every λ tried with its validation figures (docs/learning.md "Risk").
  double max_hazard = 0.0;
  double hazard_penalty = 1.0;
  std::string risk_method = "retrain";  ///< how the chosen λ's policy was made (RiskCandidate::method)
  double hazard_margin = 0.0;  ///< the chosen candidate's hazard growth (RiskCandidate::margin)
  bool risk_bound_met = true;
  /// risk_outcome_name of the choice (RiskOutcome): "met", "met by no arriving candidate" (the bound
  /// holds, but only for policies that no longer reach the goal) or "not met".
  std::string risk_outcome = "met";
  /// Room for a test (since 0.16; Scenario::risk_test_runs, 0: none or a file before 0.16) and the
  /// pooled bound it set (demonstrable_rate; 1: none).
  int risk_test_runs = 0;
  double risk_pooled_max = 1.0;
  /// The risk search's retrains: warm-started, at most this many iterations (since 0.17;
  /// Scenario::risk_retrain_iterations; 0: from scratch, as every file before 0.17).
  int risk_retrain_iterations = 0;
  std::vector<RiskCandidate> risk_candidates;
  FacetTable table;                          ///< per facet of the body mesh
};

/// Writes atomically (temporary file, renamed when complete).
void save_policy_file(const std::filesystem::path& path, const PolicyFile& policy);
/// Throws InputError naming the file when it is missing, not a policy file or inconsistent.
PolicyFile load_policy_file(const std::filesystem::path& path);

}  // namespace hopnav::rl
