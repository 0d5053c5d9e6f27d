#pragma once
/// Planning under localization uncertainty (issue 20): the rover acts on a noisy fix of where it
/// rests; a particle belief over rest points, updated hop by hop, and QMDP on it (docs/learning.md,
/// "Localization").
#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <vector>

#include "hopnav/core/random.hpp"
#include "hopnav/dynamics/hop.hpp"
#include "hopnav/rl/policy.hpp"

namespace hopnav::rl {

/// Weighted particles over rest points (weights ≥ 0, summing to 1).
struct Belief {
  std::vector<dynamics::RestPoint> particles;
  Eigen::VectorXd weights;
};

/// A fix of `rest`: the rest point nearest rest.surface + σ (g₁e₁ + g₂e₂), g standard normal, e₁,
/// e₂ the launch frame's tangent axes — isotropic on the surface, projected to the nearest facet.
/// σ [m]; 0 gives `rest` itself.
dynamics::RestPoint noisy_fix(const dynamics::HopSimulator& sim, const dynamics::RestPoint& rest, double sigma_m, core::Rng& rng);

/// Bayes' rule for one fix: w_k ∝ w_k exp(−‖z − x_k‖² / 2σ²) (the fix model of noisy_fix, the
/// tangent plane taken as the surface at the scale of σ; body frame, m). Returns the log of the
/// fix's likelihood under the belief before the update, relative to its peak, log Σ_k w_k
/// exp(−‖z − x_k‖² / 2σ²) (0: every particle on the fix); −∞, leaving the weights as they were,
/// when every weight would vanish. Below −4.5 — every particle, in effect, more than 3σ away — the
/// belief contradicted the fix (a cloud predicted too coarsely for a sharp fix, or one locked onto a
/// wrong place), and run_episodes redraws it from the fix model.
double update_belief(Belief& belief, const Eigen::Vector3d& fix, double sigma_m);

/// The same where σ depends on where the rover is (a per-facet σ map): particle k's fix density
/// is that of σ_k = sigma_m(k), w_k ∝ w_k (σ_ref/σ_k)² exp(−‖z − x_k‖² / 2σ_k²) — the 2-D
/// Gaussian's normalization kept, relative to σ_ref (the σ at the fix, > 0), so that the returned
/// log-likelihood reads as the uniform case's (which it equals when every σ_k = σ_ref).
double update_belief(Belief& belief, const Eigen::Vector3d& fix, const Eigen::VectorXd& sigma_m, double sigma_ref_m);

/// A per-facet σ map [m] (`evaluate --localization-map`): CSV with the header facet,sigma_m and
/// one row per listed facet (0-based, of the body's `faces`; blank lines and # comments allowed);
/// facets not listed get `default_sigma_m` (> 0). Vision localization is worse on bland terrain:
/// the map says where. Throws InputError naming the file and line for a bad header, row, facet
/// (out of range, listed twice) or σ (not positive and finite).
Eigen::VectorXd read_localization_map(const std::filesystem::path& path, Eigen::Index faces, double default_sigma_m);

/// Systematic resampling (equal weights after) when the effective sample size 1/Σw² falls below
/// half the particles; returns whether it resampled.
bool resample_belief(Belief& belief, core::Rng& rng);

/// QMDP (Littman, Cassandra & Kaelbling 1995): the grid action maximizing Σ_k w_k φ(x_k)ᵀθ_a over
/// the belief — the expected Q as if the state became known after this hop. It assumes the
/// learned Q of the fully observed MDP and ignores the value of information.
class QmdpPolicy final : public Policy {
 public:
  QmdpPolicy(std::shared_ptr<const surface_features::FeatureMap> features, Eigen::MatrixXd theta, const ActionGrid& grid);
  /// On a single rest point: greedy, as LearnedPolicy.
  [[nodiscard]] HopCommand act(const dynamics::RestPoint& rest, core::Rng& rng) const override;
  [[nodiscard]] HopCommand act_on_belief(const Belief& belief, const dynamics::RestPoint& fix, core::Rng& rng) const override;
  [[nodiscard]] bool uses_belief() const override { return true; }
  [[nodiscard]] std::string name() const override { return "qmdp"; }

 private:
  LearnedPolicy q_;  // the same Q: greedy on a single rest point, Q over the particles
};

}  // namespace hopnav::rl
