#pragma once
/// Checks a policy's time map against Monte Carlo rollouts: the expected time until the episode
/// ends (the time model, fit_time_to_end) at sampled facets against the mean of rollouts flown
/// from there.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/surface_features/feature_map.hpp"

namespace hopnav::rl {

struct TimeCalibrationOptions {
  int facets = 20;  ///< facets drawn by area, outside the goals and hazards
  int runs = 25;    ///< rollouts from each
  /// Facet draws and rollouts come from streams of their own (never evaluate's or train's).
  std::uint64_t seed = 1;
};

/// Per checked facet: the map's time and the rollouts' mean time [s] to the end of the episode
/// (goal, hazard, escape; the horizon for a timeout), with the standard error of that mean.
struct TimeCalibration {
  Eigen::VectorXi facet;
  Eigen::VectorXd predicted_s, measured_s, measured_se_s;
  /// Median over the facets of |predicted − measured| / measured.
  double median_relative_error = 0.0;
  /// Σ|predicted − measured| / Σ measured (errors weighted by the time at stake).
  double pooled_relative_error = 0.0;
};

/// Monte Carlo policy evaluation of the time to the end of an episode (the time model `hopnav
/// train` stores): the greedy policy of `theta` on `features` is flown `runs` times, each from the
/// rest point nearest the centroid of a facet of `mesh` drawn by area outside the goals and
/// hazards (streams of train's validation domain, mixed with `seed`); every rest state an episode
/// acts from is a sample of T(s) = time left until the episode ends (goal, hazard, escape; the
/// horizon for a timeout). Candidates: T ≈ φ(s)ᵀβ, the ridge fit (standardized features, free
/// intercept, Tikhonov weight ridge·n) at each of `ridges`, and the `alternatives` (named F × A
/// models made otherwise, e.g. FQE, fit_time_to_end). Each is fitted on the even episodes and
/// scored by its RMS error on the odd ones; the best wins (a ridge fit is then refitted on all).
/// Then the surface-local correction (TimeCorrection) of the winner's residuals: each width in
/// `correction_bandwidths` (fractions of the body's volume-equivalent radius) × each of
/// `correction_shrinkages`, and none, fitted to the even episodes' residuals and scored on the odd
/// ones the same way; the best is refitted to every episode's residuals.
struct TimeModelOptions {
  int runs = 4000;
  std::uint64_t seed = 1;
  std::vector<double> ridges = {1e-4, 1e-3, 1e-2};
  /// Assumption, not tuned on one body: from a few facets to an eighth of the body, the range over
  /// which the linear features' error (±10–30 % per facet) varies; on a generated contact binary
  /// and Itokawa the held-out choice fell on 0.03 (docs/learning.md, "Time maps").
  std::vector<double> correction_bandwidths = {0.015, 0.03, 0.06, 0.12};
  std::vector<double> correction_shrinkages = {0.25, 1.0, 4.0};
};
struct TimeModel {
  Eigen::MatrixXd time_theta;  ///< F × A [s], the shape of PolicyFile::time_theta
  TimeCorrection correction;   ///< empty when none scored best
  std::string name;            ///< the candidate chosen, with its correction
  std::vector<std::string> tried;
  std::vector<double> holdout_rmse_s;  ///< per candidate tried [s] (includes the targets' own noise)
};
TimeModel time_model_from_rollouts(const dynamics::HopSimulator& sim, const Scenario& scenario,
                                   std::shared_ptr<const surface_features::FeatureMap> features, const Eigen::MatrixXd& theta,
                                   const ActionGrid& grid, const mesh::TriMesh& mesh, const TimeModelOptions& options,
                                   const std::vector<std::pair<std::string, Eigen::MatrixXd>>& alternatives = {});

/// The policy's time map (`policy`'s θ and time model on `features`, the map rebuilt on the body)
/// at the rest points nearest the centroids of `options.facets` facets of `mesh` drawn by area,
/// against `options.runs` rollouts of the same greedy policy from each, on `sim` in `scenario`.
/// Throws InputError when the map does not match the policy or no facet lies outside the regions.
TimeCalibration calibrate_time_map(const dynamics::HopSimulator& sim, const Scenario& scenario, const PolicyFile& policy,
                                   std::shared_ptr<const surface_features::FeatureMap> features, const mesh::TriMesh& mesh,
                                   const TimeCalibrationOptions& options = {});

}  // namespace hopnav::rl
