#pragma once
/// Least-squares fitted Q-iteration (Hockman & Pavone's Algorithm 1) with linear features:
/// Q(s, a) = φ(s)ᵀ θ_a, one regularized least-squares fit per action and iteration.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

namespace hopnav::rl {

/// FQI settings, with the defaults the scenarios use.
struct FqiOptions {
  int max_iterations = 400;      ///< iteration cap
  double tolerance = 1e-4;       ///< stop when max_a ‖θ_a(k+1) − θ_a(k)‖₂ < tolerance
  /// Tikhonov weight per action: θ_a = (Φ_aᵀΦ_a + ridge·n_a·I)⁻¹ Φ_aᵀ y_a (n_a: that action's
  /// training samples; features lie in [0, 1], so ridge is relative to the Gram's scale).
  double ridge = 1e-6;
  double holdout_fraction = 0.1;  ///< samples kept out of the fit, for the held-out Bellman residual
  std::uint64_t holdout_seed = 0x5eed;  ///< which samples are held out (a hash of seed and row)
  /// Start from the least-squares fit of a goal radial value (true) or from zero.
  bool goal_radial_init = true;
};

/// The transitions FQI learns from, one row each (all rows of the same feature map).
struct FqiData {
  Eigen::MatrixXd phi;       ///< N × F features of the start states
  Eigen::MatrixXd phi_next;  ///< N × F features of the end states (rows of terminal transitions unused)
  Eigen::VectorXi action;    ///< N, in [0, actions)
  Eigen::VectorXd reward;    ///< N, immediate reward (terminal bonuses included)
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> terminal;  ///< N, 1: no value follows
  /// N, optional: the value to start from (fitted by least squares over all actions' samples)
  /// when goal_radial_init is set; empty: start from zero.
  Eigen::VectorXd initial_value;
  int actions = 0;
  double gamma = 0.99;
  /// The largest value a state can have (1 for hopnav's rewards: the goal bonus, less time).
  /// Bootstrapped values are clamped to [0, value_max]: 0 is the "stay" action, and without the
  /// upper bound least-squares FQI can diverge where one action's fit extrapolates upward and
  /// the max picks it every iteration (seen on Itokawa: growth ×1.27 per iteration).
  double value_max = 1.0;
};

/// What one iteration did.
struct FqiIteration {
  int iteration = 0;              ///< 1-based
  double max_delta = 0.0;         ///< max_a ‖Δθ_a‖₂
  double train_residual = 0.0;    ///< RMS of φ(s)ᵀθ_a − y over the training samples
  double holdout_residual = 0.0;  ///< the same over the held-out samples (NaN when none)
  double seconds = 0.0;
};

struct FqiResult {
  Eigen::MatrixXd initial_theta;  ///< F × A, where the iteration started (smart start or zero)
  Eigen::MatrixXd theta;  ///< F × A
  std::vector<FqiIteration> history;
  bool converged = false;
  double setup_seconds = 0.0;  ///< grouping and the Gram factorizations
};

/// Called after every iteration with the new θ (F × A); returning false stops early.
using FqiCallback = std::function<bool(const FqiIteration&, const Eigen::MatrixXd&)>;

/// Runs FQI: targets y = r + γ (1 − terminal) clamp(max_a' φ(s')ᵀθ_a', 0, value_max) for all
/// samples in one matrix product per block (the 0 is the "stay" action), then θ_a = G_a⁻¹ Φ_aᵀ y_a with each
/// action's Gram matrix G_a factored once (LDLᵀ) and reused every iteration, parallel over
/// actions. Deterministic: the result does not depend on the thread count. Throws InputError
/// ("fqi") for inconsistent sizes, actions out of range or non-finite data.
FqiResult fitted_q_iteration(FqiData data, const FqiOptions& options, const FqiCallback& callback = {});

/// The greedy value max(0, max_a φᵀθ_a) of each row of `phi` (N × F) and its best action.
void greedy(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& theta, Eigen::VectorXd& value, Eigen::VectorXi& best_action);

/// Whether row i is held out under `options` (a hash of the seed and the row).
bool held_out(const FqiOptions& options, std::int64_t row);

}  // namespace hopnav::rl
