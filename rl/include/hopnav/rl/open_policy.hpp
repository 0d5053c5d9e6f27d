#pragma once
/// The policies `hopnav evaluate --policy` (and the Python module) can name, built for one body
/// and scenario: the one place that turns "heuristic", "random" or a policy file into a Policy.
#include <memory>
#include <string>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/rl/policy.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/scenario.hpp"

namespace hopnav::surface_features {
class Body;
}

namespace hopnav::rl {

/// "heuristic": hop toward the nearest goal centre (HeuristicPolicy, default options, the top speed
/// of the scenario's default action grid on this body, capped at the planned direction's escape
/// speed by `sim`); "random": a uniformly random action of that grid. Throws InputError for any
/// other name.
std::unique_ptr<Policy> make_baseline_policy(const std::string& name, const std::shared_ptr<const dynamics::HopSimulator>& sim,
                                             const surface_features::Body& body, const Scenario& scenario);

/// Throws InputError naming `path` unless the policy was trained for a scenario with the same goals
/// and hazards as `scenario` (its feature map's sites).
void check_policy_scenario(const PolicyFile& trained, const std::string& path, const Scenario& scenario);

/// The policy file at `path`, checked as `hopnav evaluate` checks it: trained on `body`
/// (check_policy_body) for a scenario with `scenario`'s goals and hazards. Throws InputError naming
/// the file otherwise.
PolicyFile load_trained_policy(const std::string& path, const surface_features::Body& body, const Scenario& scenario);

/// A trained policy (loaded from `path`, already checked against `body` with check_policy_body):
/// greedy in its Q (LearnedPolicy), or, with `qmdp`, QMDP on a particle belief (QmdpPolicy).
/// Throws InputError naming `path` when its features cannot be rebuilt on the body.
std::unique_ptr<Policy> make_trained_policy(const PolicyFile& trained, const std::string& path, const std::shared_ptr<const surface_features::Body>& body,
                                            bool qmdp = false);

}  // namespace hopnav::rl
