#pragma once
/// One evaluation episode advanced hop by hop: the step run_episodes repeats, and what the Python
/// environment (HopEnv) calls, so that both fly the same hops from the same streams.
#include <cstdint>
#include <vector>

#include "hopnav/core/random.hpp"
#include "hopnav/dynamics/hop.hpp"
#include "hopnav/rl/policy.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/rl/transitions.hpp"

namespace hopnav::rl {

struct EvaluationOptions;

/// Where the episodes of an evaluation start (EvaluationOptions: the scenario start, random starts
/// within start_radius_m, or listed starts), checked once. Throws InputError when a start lies in a
/// goal or hazard, or the options contradict each other.
class EpisodeStarts {
 public:
  EpisodeStarts(const dynamics::HopSimulator& sim, const Scenario& scenario, const EvaluationOptions& options);
  /// The rest state episode r starts from (a pure function of (seed, r)).
  [[nodiscard]] dynamics::RestPoint start(std::uint64_t r) const;

 private:
  const dynamics::HopSimulator* sim_;
  const Scenario* scenario_;
  dynamics::RestPoint start_;
  dynamics::LaunchFrame frame_;
  std::vector<dynamics::RestPoint> listed_;
  double radius_m_ = 0.0;
  std::uint64_t start_seed_ = 0;
};

/// What one hop of an episode did.
struct EpisodeStep {
  dynamics::HopResult hop;
  /// goal, hazard or escape: the episode terminated; timeout: it reached the horizon (or the hop
  /// cap) and was truncated; none: it goes on from hop.rest.
  HopEvent event = HopEvent::none;
  /// The MDP's reward of the hop (hop_reward; a truncating hop earns its time cost only).
  double reward = 0.0;
  [[nodiscard]] bool terminated() const { return event == HopEvent::goal || event == HopEvent::hazard || event == HopEvent::escape; }
  [[nodiscard]] bool truncated() const { return event == HopEvent::timeout; }
};

/// Episode r of an evaluation with options (seed, validation, max_hops) from `start`: its hops
/// come from the stream (seed, r) of evaluate's (or validation's) domain, its policy and fix
/// draws from the episode's own streams — the same numbers run_episodes uses for episode r.
/// The simulator and scenario must outlive it.
class Episode {
 public:
  Episode(const dynamics::HopSimulator& sim, const Scenario& scenario, const EvaluationOptions& options, const dynamics::RestPoint& start,
          std::uint64_t r);
  /// Flies `command` from the current rest state (Error when the episode is over).
  EpisodeStep step(const HopCommand& command);
  /// The policy's command at the current rest state, drawn with the episode's policy stream.
  [[nodiscard]] HopCommand act(const Policy& policy) { return policy.act(rest_, policy_rng_); }
  [[nodiscard]] const dynamics::RestPoint& rest() const { return rest_; }
  [[nodiscard]] double time_s() const { return time_s_; }  ///< since the start [s] (the horizon once truncated)
  [[nodiscard]] int hops() const { return hops_; }
  [[nodiscard]] bool over() const { return event_ != HopEvent::none; }
  /// How it ended (none while it goes on).
  [[nodiscard]] HopEvent event() const { return event_; }
  [[nodiscard]] std::uint64_t index() const { return r_; }
  [[nodiscard]] core::Rng& policy_rng() { return policy_rng_; }
  [[nodiscard]] core::Rng& fix_rng() { return fix_rng_; }

 private:
  const dynamics::HopSimulator* sim_;
  const Scenario* scenario_;
  std::uint64_t r_;
  std::uint64_t hop_seed_;
  std::uint64_t max_hops_;
  core::Rng policy_rng_, fix_rng_;
  dynamics::RestPoint rest_;
  double time_s_ = 0.0;
  int hops_ = 0;
  HopEvent event_ = HopEvent::none;
};

}  // namespace hopnav::rl
