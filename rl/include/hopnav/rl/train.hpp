#pragma once
/// Training a policy for a scenario from a hop dataset, with feature-set selection by held-out
/// Bellman error: the one-shot function behind `hopnav train`.
#include <functional>
#include <string>
#include <vector>

#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/scenario.hpp"

namespace hopnav::raycast {
class Scene;
}

namespace hopnav::rl {

/// Called after every FQI iteration of candidate `spec`.
using TrainProgress = std::function<void(const std::string& spec, const FqiIteration&)>;

/// Labels the samples for the scenario, then for each candidate feature spec (empty: the
/// scenario's feature_candidates, or its features) builds the feature map (sites: the scenario's
/// goals and hazards), evaluates φ(s) and φ(s′) and runs FQI; keeps the candidate with the lowest
/// final held-out residual and fills its per-facet table. The smart start fits the goal radial
/// value with a length of a quarter of the body's mean vertex distance from its centroid.
/// `scene` must be built from `data.mesh`; `heading_axis` as for FeatureMap. Throws InputError when the samples were made on
/// another body or with another action grid than the scenario's.
PolicyFile train_policy(const surface_features::SurfaceData& data, const raycast::Scene& scene, const HopSamples& samples,
                        const SampleFileInfo& info, const Scenario& scenario, const Eigen::Vector3d& heading_axis,
                        std::vector<std::string> candidates = {},
                        const TrainProgress& progress = {});

}  // namespace hopnav::rl
