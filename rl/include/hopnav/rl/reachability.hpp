#pragma once
/// Is a scenario feasible at all? The fastest chain of hops the dataset actually observed from the
/// start to a goal: an optimistic bound (each link is the luckiest outcome seen for its facet),
/// so a scenario it cannot connect within the horizon is one no policy can be expected to solve.
#include <cstdint>

#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/scenario.hpp"

namespace hopnav::rl {

struct Reachability {
  bool reachable = false;  ///< some chain of observed hops reaches a goal
  double time_s = 0.0;     ///< the fastest such chain's flight time [s] (0 when unreachable)
  int hops = 0;            ///< its hops
  std::int64_t facets_reached = 0;  ///< facets some chain from the start reaches (goal or not)
};

/// Dijkstra over facets: every labelled sample (label_transitions) whose event is none or goal is
/// an edge from its start facet to its end facet (or to the goal) costing its flight time; hazard
/// and escape hops are no edges. The chain starts at any facet a sample starts from within one
/// goal radius of the scenario start (or the nearest sample start when none is). Throws InputError when the facet indices do not fit
/// `facets` (the body's face count).
Reachability observed_reachability(const HopSamples& samples, const Scenario& scenario, std::int64_t facets);

}  // namespace hopnav::rl
