#pragma once
/// Training a policy for a scenario from a hop dataset, with the learner's feature set and
/// regularization selected by validation rollouts: the one-shot function behind `hopnav train`.
#include <filesystem>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/scenario.hpp"

namespace hopnav::surface_features {
class Body;
}

namespace hopnav::rl {

/// Called after every FQI iteration of candidate `spec`.
using TrainProgress = std::function<void(const std::string& spec, const FqiIteration&)>;

struct TrainOptions {
  /// Candidate feature specs (empty: the scenario's feature_candidates, or its features).
  std::vector<std::string> feature_specs;
  /// The kernel averager's feature specs (empty: the scenario's kernel_features).
  std::vector<std::string> kernel_specs;
  /// Candidate ridge values (empty: the scenario's ridge_candidates, or its fqi.ridge).
  std::vector<double> ridges;
  /// Validation rollouts per candidate: half from the scenario start, half from random starts
  /// within 3 goal radii of it (EvaluationOptions::start_radius_m), all in the validation domain
  /// of streams (never evaluate's). 0: no rollouts; the lowest held-out residual is kept.
  int validation_runs = 200;
  std::uint64_t validation_seed = 1;
  /// The learners to try, of "robust" (docs/learning.md), "plain" (the reference work's FQI) and
  /// "lspi" (least_squares_policy_iteration), "kernel" (the averager, on the scenario's
  /// kernel_features instead of the feature candidates): robust at each ridge, plain at the
  /// scenario's plain_ridge, lspi at its lspi_ridge, kernel at its kernel_ridge (each at the
  /// given `ridges` when those are given too).
  /// Empty: the scenario's fqi settings at each ridge, plus plain when plain_candidate (and no
  /// ridges are given), plus lspi when lspi_candidate, plus kernel when kernel_candidate.
  std::vector<std::string> learners;
  /// ≥ 0: overrides the scenario's max_hazard (the risk bound on P(hazard) from the start; 0: none).
  double max_hazard = -1.0;
  /// > 0: overrides the scenario's FQI iteration cap (fqi.max_iterations).
  int max_iterations = 0;
  /// The reference work's least-squares FQI as the scenario's learner (no standardization, pooled
  /// shrinkage, cross-fitting or averaging): an ablation (`train --plain-fqi`).
  bool plain_fqi = false;
  /// Status lines (what was read); the caller prints them.
  std::function<void(const std::string&)> status;
};

/// Everything `hopnav train` does. Checks first, throwing InputError: the scenario was written for
/// the body's shape; the sample file (named in the error) is a valid dataset made on this body
/// (mesh digest) with its physics and the scenario's action grid. Then labels the samples for the
/// scenario, and for each candidate feature spec builds the feature map on the body (sites: the
/// scenario's goals and hazards; their geodesics computed once for every candidate), evaluates
/// φ(s) and φ(s′) and runs FQI for each ridge; keeps the candidate selected as below and fills
/// its per-facet table. The smart start fits the goal radial value with a length of a
/// quarter of the body's mean vertex distance from its centroid. The policy records the body's
/// physics and the sample file. Every candidate is (feature spec, ridge); each is flown for
/// validation_runs validation episodes and the one with the highest Wilson 95 % lower bound of
/// success wins, ties (lower bounds within 0.01 of the best) going to the smallest mean time of
/// the successful runs. Above Scenario::selection_transitions the linear candidates are first
/// screened by successive halving on nested subsamples of the rows. A candidate about to lead is
/// retrained at its ridge ÷ and × Scenario::selection_plateau and competes with the lower bound
/// of the three fits' validation runs pooled, or its own where lower (the plateau check); a
/// retrain whose own lower bound is above the leader's (pooled) validation success becomes a
/// candidate, checked in turn (the walk into a plateau, at most 3 steps). The policy file records every candidate with
/// its figures and the rows it saw, the plateau retrains too.
PolicyFile train_policy(const std::shared_ptr<const surface_features::Body>& body, const std::filesystem::path& samples_file,
                        const Scenario& scenario, const TrainOptions& options = {}, const TrainProgress& progress = {});

}  // namespace hopnav::rl
