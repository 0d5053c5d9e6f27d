#pragma once
/// Least-squares fitted Q-iteration (Hockman & Pavone's Algorithm 1) with linear features:
/// Q(s, a) = φ(s)ᵀ θ_a, one regularized least-squares fit per action and iteration.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

namespace hopnav::rl {

/// FQI settings, with the defaults the scenarios use. The defaults make the robust learner of
/// docs/learning.md ("The learner"); standardize = pooled_shrinkage = cross_fit = false and
/// average_last = 1 give the plain least-squares FQI of the reference work (an ablation).
struct FqiOptions {
  int max_iterations = 100;  ///< iteration cap
  /// Stop when the bootstrapped values clamp(V(s′)) at the sampled (non-terminal) next states
  /// change by less than this, RMS, from one iteration to the next (value units: the goal bonus is 1).
  double tolerance = 2e-3;
  /// Tikhonov weight per sample: action a's fit pays ridge·n_a·‖P(θ_a − θ_pool)‖² (n_a: its
  /// training samples; P leaves the intercept out; θ_pool the pooled fit, or 0 without
  /// pooled_shrinkage). With standardized features ridge is relative to unit variance.
  double ridge = 1e-2;
  double holdout_fraction = 0.1;  ///< samples kept out of the fit, for the held-out Bellman residual
  std::uint64_t holdout_seed = 0x5eed;  ///< which samples are held out (a hash of seed and row)
  /// Start from the least-squares fit of a goal radial value (true) or from zero.
  bool goal_radial_init = true;
  /// Centre and scale every non-constant feature to unit variance over the training rows and
  /// leave the constant feature (the intercept) unpenalized. Without it, features in [0, 1] with
  /// small second moments are switched off by the ridge one group at a time, and Q shrinks to 0.
  bool standardize = true;
  /// Shrink each action's parameters toward one fit pooled over all actions rather than toward
  /// 0: actions with few informative samples borrow the pooled shape instead of collapsing.
  bool pooled_shrinkage = true;
  /// The pooled fit's own Tikhonov weight per sample (a light one: it sees every action's rows).
  double pooled_ridge = 1e-4;
  /// Cross-fitted ("double") FQI against the maximization bias: the training rows split in two
  /// folds by a hash; each fold's targets take the action its own fit prefers and the value the
  /// other fold's fit gives it (van Hasselt 2010's double estimator); the policy is the mean of
  /// the two fits.
  bool cross_fit = true;
  /// When the cap is reached without converging, θ is the mean of the last this many iterates
  /// (Polyak–Ruppert tail averaging; 1: the last iterate).
  int average_last = 20;
  /// The learner: fitted Q-iteration (the default) or least-squares policy iteration (LSPI,
  /// Lagoudakis & Parr 2003; an ablation on the same data and features, see
  /// least_squares_policy_iteration). LSPI uses standardize, ridge, holdout and max_iterations
  /// (its policy iterations); pooled shrinkage, cross-fitting, averaging and the clamps are FQI's.
  ///
  /// Method::averager is the kernel averager (Ormoneit & Sen 2002; Gordon 1995's averagers): the
  /// features must be non-negative weights summing to 1 per row, apart from constant columns
  /// (geodesic-kernel:M), and each action's parameter at centre c is the weighted mean of its
  /// targets, θ_a(c) = (Σᵢ wᵢc yᵢ + m·pool(c)) / (Σᵢ wᵢc + m), shrunk toward the mean over all
  /// actions with m = ridge·n_a/M pseudo-samples. Q(s, a) = Σ_c w_c(s) θ_a(c) is then an average of
  /// averages, so the iteration is a γ-contraction in the max norm and converges — the guarantee
  /// least squares lacks. No standardization; cross_fit and average_last apply as for FQI.
  enum class Method { fqi, lspi, averager } method = Method::fqi;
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
  /// F × A, optional: the θ to start from (caller's feature units), in place of initial_value's
  /// fit or zero — a warm start, e.g. the risk search's retrains from the risk-neutral fit
  /// (Scenario::risk_retrain_iterations). FQI and the averager; LSPI, which starts from a policy,
  /// rejects it.
  Eigen::MatrixXd start_theta;
  int actions = 0;
  double gamma = 0.99;
  /// Bootstrapped values are clamped to [value_min, value_max]. value_max: the largest value a
  /// state can have (1 for hopnav's rewards: the goal bonus, less time); without it least-squares
  /// FQI can diverge where one action's fit extrapolates upward and the max picks it every
  /// iteration (seen on Itokawa: growth ×1.27 per iteration). value_min: 0 is the reference work's
  /// "stay" action; hopnav train passes the lowest return an episode can earn instead, because
  /// a floor at 0 stops value from propagating where the goal is more than t_max away (Eros
  /// uphill: V = 0 everywhere) and biases noisy targets near 0 upward.
  double value_min = 0.0;
  double value_max = 1.0;
  /// N, optional: fitted Q *evaluation* of a fixed policy (FQE, Le et al. 2019) instead of
  /// control — each row bootstraps Q(s′, next_action) instead of the greedy action. With it
  /// gamma may be 1 (an undiscounted cost such as time, bounded by value_max) and cross_fit is
  /// not needed (no maximization, no maximization bias). Empty: FQI (the max).
  Eigen::VectorXi next_action;
  /// F, optional: columns with the same group ≥ 0 are standardized with one shared scale (the
  /// root mean of their variances) instead of each its own, so that a partition of unity
  /// (geodesic-kernel, surface_features::FeatureMap::scale_groups) keeps its shape and the ridge
  /// weighs all of its columns alike — scaled alone, a kernel column that few samples reach is
  /// blown up to unit variance and its weight escapes the ridge. < 0, or empty: each column alone.
  Eigen::VectorXi scale_group;
};

/// What one iteration did.
struct FqiIteration {
  int iteration = 0;              ///< 1-based
  double max_delta = 0.0;         ///< max_a ‖Δθ_a‖₂ (the policy's θ, original feature units)
  double train_residual = 0.0;    ///< RMS of φ(s)ᵀθ_a − y over the training samples
  double holdout_residual = 0.0;  ///< the same over the held-out samples (NaN when none)
  double seconds = 0.0;
  double value_delta = 0.0;  ///< RMS over the sampled non-terminal next states of ΔV(s′) (what convergence tests)
};

struct FqiResult {
  Eigen::MatrixXd initial_theta;  ///< F × A, where the iteration started (smart start or zero)
  Eigen::MatrixXd theta;  ///< F × A, in the caller's feature units (standardization undone)
  bool averaged = false;  ///< θ is the tail average (the cap was reached)
  std::vector<FqiIteration> history;
  bool converged = false;
  double setup_seconds = 0.0;  ///< grouping and the Gram factorizations
};

/// Called after every iteration with the new θ (F × A); returning false stops early.
using FqiCallback = std::function<bool(const FqiIteration&, const Eigen::MatrixXd&)>;

/// Runs FQI: targets y = r + γ (1 − terminal) clamp(Q(s′, a*), value_min, value_max) for all samples in
/// one matrix product per block (a* the greedy action, chosen and
/// valued as `cross_fit` says), then per action the penalized least-squares fit of FqiOptions
/// with each fold's and action's matrix factored once (LDLᵀ) and reused every iteration,
/// parallel over actions. The callback sees the policy's θ in the caller's units.
/// Deterministic: the result does not depend on the thread count. Throws InputError ("fqi") for
/// inconsistent sizes, actions out of range or non-finite data.
FqiResult fitted_q_iteration(const FqiData& data, const FqiOptions& options, const FqiCallback& callback = {});

/// LSPI: policy iteration where each policy π is evaluated by LSTDQ on the transitions, solving
/// Σᵢ ψᵢ (ψᵢ − γ(1 − termᵢ) ψ(s′ᵢ, π(s′ᵢ)))ᵀ w + ridge·n_a·P w = Σᵢ ψᵢ rᵢ for all actions' parameters at
/// once (ψ(s, a): φ(s) in action a's block; standardized features as in FqiOptions), then π ← greedy(w),
/// starting from the greedy policy of the least-squares fit of `initial_value` (or action 0).
/// Stops when fewer than `options.tolerance` of the sampled next states change their greedy action
/// (or at max_iterations). One dense solve of size F·A per iteration (F·A ≈ 5000: seconds).
/// Result as FqiResult (history: value_delta = RMS change of V(s′), max_delta = fraction of changed actions).
FqiResult least_squares_policy_iteration(const FqiData& data, const FqiOptions& options, const FqiCallback& callback = {});

/// The expected time [s] until the episode ends (goal, hazard, escape, or the scenario's horizon)
/// when the greedy policy of `theta` is flown: FQE of the hop times t on the same transitions
/// (`data`: FQI's rows; the rewards are replaced by t/t_max, every terminal row ends the sum),
/// Q_T(s, a) = t + Q_T(s′, π(s′)), clamped to [0, horizon_s], fitted with `options` (cross_fit
/// off, start from 0). Returns F × A parameters in seconds: T(s) = φ(s)ᵀ result.col(π(s)).
/// One candidate of the time model (time_model_from_rollouts); the model alone with time_model = "fqe".
Eigen::MatrixXd fit_time_to_end(FqiData data, const Eigen::VectorXd& hop_time_s, const Eigen::MatrixXd& theta, double t_max_s,
                                double horizon_s, FqiOptions options);

/// The probability that the episode ends in a hazard when the greedy policy of `theta` is flown:
/// FQE as fit_time_to_end with the reward 1 on the rows in `hazard` (1: the hop ended in a
/// hazard, else 0), γ = 1, clamped to [0, 1]. Returns F × A: P_H(s, a) = φ(s)ᵀ result.col(a). The
/// critic of the risk search's penalized-critic candidates (docs/learning.md, "Risk").
Eigen::MatrixXd fit_hazard_to_end(FqiData data, const Eigen::VectorXd& hazard, const Eigen::MatrixXd& theta, FqiOptions options);

/// The greedy value max(0, max_a φᵀθ_a) of each row of `phi` (N × F) and its best action.
void greedy(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& theta, Eigen::VectorXd& value, Eigen::VectorXi& best_action);

/// The learner's name in tables and policy files: "kernel" (the averager), "lspi", "plain" (FQI with standardize,
/// pooled_shrinkage and cross_fit off: the reference work's) or "robust".
const char* learner_name(const FqiOptions& options);

/// Whether row i is held out under `options` (a hash of the seed and the row).
bool held_out(const FqiOptions& options, std::int64_t row);

}  // namespace hopnav::rl
