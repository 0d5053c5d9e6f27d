#pragma once
/// Monte Carlo evaluation of a policy in a scenario: independent episodes from the start point
/// until a goal, a hazard, an escape or the horizon.
#include <Eigen/Core>
#include <cstdint>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/rl/policy.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/rl/transitions.hpp"

namespace hopnav::rl {

struct EvaluationOptions {
  int runs = 1000;
  /// The episodes flown are first_run … first_run + runs − 1 of the seed's streams: flying them
  /// in chunks (0…k−1, then k…) gives the episodes of one run.
  int first_run = 0;
  /// Episode r draws its hops from streams derived from (seed, r) in a domain of their own
  /// (mixed with a tag), so they never repeat the training dataset's streams (seed, i).
  std::uint64_t seed = 1;
  int max_hops = 10000;  ///< an episode still going after this many hops is a timeout
  /// 0: every episode starts at the scenario start. > 0 [m]: episode r starts at the rest point
  /// nearest a point drawn uniformly on the disc of this radius in the start's tangent plane
  /// (from stream r of its own), redrawn while it lies in a goal or hazard (the scenario start
  /// after 100 draws).
  double start_radius_m = 0.0;
  /// Draw hops, choices and starts from the validation domain of streams (train's selection)
  /// instead of evaluate's: the two never share a stream.
  bool validation = false;
  /// Not empty: episode r starts at the rest point nearest starts.row(r % rows) [m, body frame]
  /// instead (start_radius_m must be 0; each must lie outside the goals and hazards).
  Points3 starts;
  /// Record every rest state an episode acts from, and the time left until it ends
  /// (Episodes::states, remaining_s): the data of Monte Carlo policy evaluation.
  bool record_states = false;
  /// > 0 [m]: the policy acts on a fix of each rest point (localization.hpp noisy_fix, from a
  /// stream of its own) while the hop is flown from the true one; a policy that uses_belief() also
  /// gets a particle belief of belief_particles particles, drawn around the first fix and then
  /// predicted through each hop (the simulator from every particle, on streams of its own;
  /// particles whose predicted hop would have ended the episode get weight 0), weighted by each
  /// new fix, resampled when its effective size falls below half.
  double localization_sigma_m = 0.0;
  /// Not empty: σ per facet of the contact mesh [m] (read_localization_map), instead of one
  /// localization_sigma_m everywhere: a fix of a rover at rest on facet f is off by σ(f), and the
  /// belief weighs each particle by the σ of its own facet.
  Eigen::VectorXd localization_sigma_facet_m;
  int belief_particles = 32;
};

/// One row per episode.
struct Episodes {
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> event;  ///< HopEvent: goal (success), hazard, escape or timeout
  Eigen::VectorXd time_s;   ///< episode time at its end [s]
  Eigen::VectorXi hops;
  /// With EvaluationOptions::record_states, one row per decision, episodes in order: the rest
  /// state [m] and the time [s] from it to the episode's end (the horizon for a timeout).
  Points3 states;
  Eigen::VectorXd remaining_s;
  [[nodiscard]] Eigen::Index rows() const { return event.size(); }
};

/// Runs the episodes in parallel; episode r is a pure function of (seed, r): the same whatever
/// the thread count. Throws InputError when the start point lies in a goal or hazard.
Episodes run_episodes(const dynamics::HopSimulator& sim, const Scenario& scenario, const Policy& policy, const EvaluationOptions& options);

/// An estimate with its 95 % interval.
struct Estimate {
  double value = 0.0, lo = 0.0, hi = 0.0;
};

/// Rates are fractions with Wilson score intervals; the mean time (of successes) and mean hops
/// (of all episodes) have normal intervals; the median time a distribution-free order-statistic
/// interval. Times in hours; NaN where there is no success.
struct EvaluationSummary {
  int runs = 0;
  Estimate success, hazard, escape, timeout;
  Estimate mean_time_h, median_time_h, mean_hops;
};
EvaluationSummary summarize(const Episodes& episodes);

/// The rate k/n with its Wilson score 95 % interval (NaNs for n = 0).
Estimate wilson_interval(Eigen::Index k, Eigen::Index n);

}  // namespace hopnav::rl
