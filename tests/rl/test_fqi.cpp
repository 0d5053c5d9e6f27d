#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <oneapi/tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/rl/fqi.hpp"

using namespace hopnav;
using namespace hopnav::rl;

namespace {

/// A 5 × 5 grid world: 4 moves, each going where intended with probability 0.8 and to either
/// side with 0.1 (walls keep the agent in place); step reward −0.04, the goal corner ends with
/// +1 − 0.04, a pit ends with −1 − 0.04. Every (state, action) is sampled 10 times with the
/// outcomes in their exact proportions, so the least-squares fits with one-hot features are the
/// exact expectations and FQI must reproduce value iteration on the true MDP.
struct Grid {
  static constexpr int n = 5, states = n * n, actions = 4, goal = states - 1, pit = 12;
  static int move(int s, int a) {
    const int x = s % n, y = s / n;
    const int dx[4] = {1, 0, -1, 0}, dy[4] = {0, 1, 0, -1};
    const int nx = x + dx[a], ny = y + dy[a];
    return nx < 0 || ny < 0 || nx >= n || ny >= n ? s : ny * n + nx;
  }
  static double reward(int next) { return -0.04 + (next == goal ? 1.0 : next == pit ? -1.0 : 0.0); }
  static bool terminal(int next) { return next == goal || next == pit; }
  /// (next state, probability) of (s, a).
  static std::array<std::pair<int, double>, 3> outcomes(int s, int a) {
    return {{{move(s, a), 0.8}, {move(s, (a + 1) % 4), 0.1}, {move(s, (a + 3) % 4), 0.1}}};
  }
};

FqiData grid_data(int copies = 1) {
  FqiData d;
  std::vector<std::array<int, 3>> rows;  // s, a, s'
  for (int copy = 0; copy < copies; ++copy)
  for (int s = 0; s < Grid::states; ++s) {
    if (Grid::terminal(s)) continue;
    for (int a = 0; a < Grid::actions; ++a) {
      const auto o = Grid::outcomes(s, a);
      for (int k = 0; k < 8; ++k) rows.push_back({s, a, o[0].first});
      rows.push_back({s, a, o[1].first});
      rows.push_back({s, a, o[2].first});
    }
  }
  const auto m = static_cast<Eigen::Index>(rows.size());
  d.phi = Eigen::MatrixXd::Zero(m, Grid::states);
  d.phi_next = Eigen::MatrixXd::Zero(m, Grid::states);
  d.action.resize(m);
  d.reward.resize(m);
  d.terminal.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const auto [s, a, t] = rows[static_cast<std::size_t>(i)];
    d.phi(i, s) = 1.0;
    d.phi_next(i, t) = 1.0;
    d.action(i) = a;
    d.reward(i) = Grid::reward(t);
    d.terminal(i) = Grid::terminal(t) ? 1 : 0;
  }
  d.actions = Grid::actions;
  d.gamma = 0.95;
  return d;
}

/// Value iteration on the exact MDP with the same "stay" floor and value cap as FQI.
Eigen::MatrixXd value_iteration(double gamma) {
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(Grid::states, Grid::actions);
  for (int it = 0; it < 5000; ++it) {
    Eigen::MatrixXd next = Eigen::MatrixXd::Zero(Grid::states, Grid::actions);
    for (int s = 0; s < Grid::states; ++s) {
      if (Grid::terminal(s)) continue;
      for (int a = 0; a < Grid::actions; ++a) {
        for (const auto& [t, p] : Grid::outcomes(s, a)) {
          const double v = Grid::terminal(t) ? 0.0 : std::clamp(q.row(t).maxCoeff(), 0.0, 1.0);
          next(s, a) += p * (Grid::reward(t) + gamma * v);
        }
      }
    }
    const double change = (next - q).cwiseAbs().maxCoeff();
    q = next;
    if (change < 1e-14) break;
  }
  return q;
}

FqiOptions exact_options() {
  FqiOptions o;
  o.standardize = o.pooled_shrinkage = o.cross_fit = false;  // the plain estimator: exact on exact data
  o.average_last = 1;
  o.ridge = 0.0;
  o.holdout_fraction = 0.0;
  o.tolerance = 1e-9;
  o.max_iterations = 5000;
  o.goal_radial_init = false;
  return o;
}

/// grid_data's one-hot features behind a constant column (the intercept standardization needs).
FqiData with_intercept(const FqiData& d) {
  FqiData out = d;
  const Eigen::Index m = d.phi.rows();
  out.phi.resize(m, d.phi.cols() + 1);
  out.phi_next.resize(m, d.phi.cols() + 1);
  out.phi << Eigen::VectorXd::Ones(m), d.phi;
  out.phi_next << Eigen::VectorXd::Ones(m), d.phi_next;
  return out;
}

/// The robust learner with one fit per action (no cross-fitting), so that comparisons are exact.
FqiOptions standardized_options() {
  FqiOptions o;
  o.ridge = 1e-2;
  o.holdout_fraction = 0.0;
  o.max_iterations = 30;
  o.goal_radial_init = false;
  o.cross_fit = false;
  return o;
}

}  // namespace

TEST(Fqi, GridWorldConvergesToValueIteration) {
  FqiData d = grid_data();
  const double gamma = d.gamma;
  const FqiResult r = fitted_q_iteration(std::move(d), exact_options());
  ASSERT_TRUE(r.converged);
  const Eigen::MatrixXd exact = value_iteration(gamma);
  double worst = 0.0;
  for (int s = 0; s < Grid::states; ++s) {
    if (Grid::terminal(s)) continue;
    worst = std::max(worst, (r.theta.row(s) - exact.row(s)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-3) << "after " << r.history.size() << " iterations";
  // The learned greedy policy heads for the goal from the start corner (right or up), and the
  // value there is positive but below the goal's +1.
  Eigen::Index best = 0;
  r.theta.row(0).maxCoeff(&best);
  EXPECT_TRUE(best == 0 || best == 1);
  EXPECT_GT(r.theta.row(0).maxCoeff(), 0.2);
  EXPECT_LT(r.theta.row(Grid::goal - 1).maxCoeff(), 1.0);
}

TEST(Fqi, ResidualsHeldOutAndDeterministicAcrossThreads) {
  FqiOptions o = exact_options();
  o.holdout_fraction = 0.2;
  o.ridge = 1e-6;
  o.max_iterations = 200;
  FqiResult one, two;
  {
    const tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = fitted_q_iteration(grid_data(6), o);  // 5,520 rows: more than one 4096-row block
  }
  {
    const tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = fitted_q_iteration(grid_data(6), o);
  }
  EXPECT_EQ(one.theta, two.theta);
  ASSERT_EQ(one.history.size(), two.history.size());
  for (std::size_t i = 0; i < one.history.size(); ++i) {
    EXPECT_EQ(one.history[i].train_residual, two.history[i].train_residual);
    EXPECT_EQ(one.history[i].holdout_residual, two.history[i].holdout_residual);
  }
  // Held-out residuals exist and, with the outcomes' noise, stay of the order of the training ones.
  const FqiIteration& last = one.history.back();
  EXPECT_TRUE(std::isfinite(last.holdout_residual));
  EXPECT_GT(last.train_residual, 0.0);
  EXPECT_LT(last.holdout_residual, 10.0 * last.train_residual + 0.1);
}

TEST(Fqi, GoalRadialStartIsTheLeastSquaresFit) {
  FqiData d = grid_data();
  // A value that is exactly representable (one-hot): the first iterate starts from it, so after
  // one iteration the parameters must differ from a zero start.
  d.initial_value = Eigen::VectorXd::Constant(d.phi.rows(), 0.5);
  FqiOptions o = exact_options();
  o.goal_radial_init = true;
  o.max_iterations = 1;
  const FqiResult warm = fitted_q_iteration(d, o);
  o.goal_radial_init = false;
  const FqiResult cold = fitted_q_iteration(d, o);
  // One step from θ0 = 0.5 everywhere: y = r + γ·0.5 for non-terminal next states.
  EXPECT_GT((warm.theta - cold.theta).cwiseAbs().maxCoeff(), 0.1);
}

TEST(Fqi, RejectsInconsistentInput) {
  FqiData d = grid_data();
  d.action(0) = 7;
  EXPECT_THROW(fitted_q_iteration(d, exact_options()), InputError);
  FqiData e = grid_data();
  e.reward(3) = std::nan("");
  EXPECT_THROW(fitted_q_iteration(e, exact_options()), InputError);
  FqiData f = grid_data();
  f.phi_next.conservativeResize(f.phi_next.rows() - 1, Eigen::NoChange);
  EXPECT_THROW(fitted_q_iteration(f, exact_options()), InputError);
  FqiData g = grid_data();
  g.gamma = 1.0;
  EXPECT_THROW(fitted_q_iteration(g, exact_options()), InputError);
}

TEST(Fqi, GreedyPicksTheLargestAndFloorsAtStay) {
  Eigen::MatrixXd phi(2, 1);
  phi << 1.0, -1.0;
  Eigen::MatrixXd theta(1, 3);
  theta << 0.2, 0.7, 0.1;
  Eigen::VectorXd v;
  Eigen::VectorXi a;
  greedy(phi, theta, v, a);
  EXPECT_EQ(a(0), 1);
  EXPECT_DOUBLE_EQ(v(0), 0.7);
  EXPECT_EQ(a(1), 2);
  EXPECT_DOUBLE_EQ(v(1), 0.0);  // every action negative: staying (0) is better
}

namespace {

/// Two states: from s every action leads (reward 0) to s′, where every one of `actions` actions
/// ends the episode with a reward drawn from N(0.5, 0.3²). True values: Q(s′, ·) = 0.5 and
/// Q(s, ·) = γ·0.5; the max over noisy per-action fits at s′ overestimates V(s′).
FqiData bias_data(int actions, int per_action, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.5, 0.3);
  const Eigen::Index m = 2LL * actions * per_action;
  FqiData d;
  d.phi = Eigen::MatrixXd::Zero(m, 2);
  d.phi_next = Eigen::MatrixXd::Zero(m, 2);
  d.action.resize(m);
  d.reward.resize(m);
  d.terminal.resize(m);
  Eigen::Index i = 0;
  for (int a = 0; a < actions; ++a) {
    for (int k = 0; k < per_action; ++k, ++i) {  // s → s′
      d.phi(i, 0) = 1.0;
      d.phi_next(i, 1) = 1.0;
      d.action(i) = a;
      d.reward(i) = 0.0;
      d.terminal(i) = 0;
    }
    for (int k = 0; k < per_action; ++k, ++i) {  // s′ → end
      d.phi(i, 1) = 1.0;
      d.action(i) = a;
      d.reward(i) = noise(rng);
      d.terminal(i) = 1;
    }
  }
  d.actions = actions;
  d.gamma = 0.9;
  return d;
}

}  // namespace

TEST(Fqi, CrossFittingRemovesTheMaximizationBias) {
  // Ten datasets; the plain estimator's V(s) exceeds γ·0.5 by about γ·0.3·E[max of 32 normals]/√40
  // ≈ 0.09, the cross-fitted one is unbiased or pessimistic.
  FqiOptions plain = exact_options();
  plain.max_iterations = 50;
  FqiOptions cross = plain;
  cross.cross_fit = true;
  double bias_plain = 0.0, bias_cross = 0.0;
  const int reps = 10;
  for (int rep = 0; rep < reps; ++rep) {
    const FqiData d = bias_data(32, 40, 100U + static_cast<unsigned>(rep));
    const double truth = d.gamma * 0.5;
    bias_plain += (fitted_q_iteration(d, plain).theta.row(0).maxCoeff() - truth) / reps;
    bias_cross += (fitted_q_iteration(d, cross).theta.row(0).maxCoeff() - truth) / reps;
  }
  EXPECT_GT(bias_plain, 0.06);
  EXPECT_LT(bias_cross, 0.03);
  EXPECT_GT(bias_cross, -0.08);
}

TEST(Fqi, StandardizedFitIgnoresFeatureUnits) {
  // With a constant feature, the standardized learner's Q is invariant to each feature's scale
  // and offset (the ridge acts on unit-variance features, the intercept is free); the plain one's
  // is not.
  const FqiData base = with_intercept(grid_data());
  FqiData scaled = base;
  for (Eigen::Index j = 1; j <= Grid::states; ++j) {
    const double c = 0.01 * static_cast<double>(j), off = 0.1 * static_cast<double>(j % 3);
    scaled.phi.col(j) = (c * base.phi.col(j)).array() + off;
    scaled.phi_next.col(j) = (c * base.phi_next.col(j)).array() + off;
  }
  FqiOptions o = standardized_options();
  const FqiResult a = fitted_q_iteration(base, o), b = fitted_q_iteration(scaled, o);
  const Eigen::MatrixXd qa = base.phi * a.theta, qb = scaled.phi * b.theta;
  EXPECT_LT((qa - qb).cwiseAbs().maxCoeff(), 1e-8);
  o.standardize = false;
  const FqiResult c = fitted_q_iteration(base, o), e = fitted_q_iteration(scaled, o);
  EXPECT_GT((base.phi * c.theta - scaled.phi * e.theta).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Fqi, AScaleGroupSharesOneScale) {
  // Columns in one scale group are standardized together: Q is invariant to a scale common to
  // the group (and to offsets), not to each column's own, as it is without the group.
  FqiData base = with_intercept(grid_data());
  base.scale_group = Eigen::VectorXi::Zero(Grid::states + 1);
  base.scale_group(0) = -1;
  FqiData common = base, own = base;
  for (Eigen::Index j = 1; j <= Grid::states; ++j) {
    const double c = 0.01 * static_cast<double>(j), off = 0.1 * static_cast<double>(j % 3);
    common.phi.col(j) = (0.37 * base.phi.col(j)).array() + off;
    common.phi_next.col(j) = (0.37 * base.phi_next.col(j)).array() + off;
    own.phi.col(j) = (c * base.phi.col(j)).array() + off;
    own.phi_next.col(j) = (c * base.phi_next.col(j)).array() + off;
  }
  const FqiOptions o = standardized_options();
  const FqiResult a = fitted_q_iteration(base, o), b = fitted_q_iteration(common, o), c = fitted_q_iteration(own, o);
  EXPECT_LT((base.phi * a.theta - common.phi * b.theta).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_GT((base.phi * a.theta - own.phi * c.theta).cwiseAbs().maxCoeff(), 1e-3);
  own.scale_group.resize(0);
  base.scale_group.resize(0);
  const FqiResult e = fitted_q_iteration(base, o), g = fitted_q_iteration(own, o);
  EXPECT_LT((base.phi * e.theta - own.phi * g.theta).cwiseAbs().maxCoeff(), 1e-8);
  base.scale_group = Eigen::VectorXi::Zero(3);
  EXPECT_THROW((void)fitted_q_iteration(base, o), InputError);
}

TEST(Fqi, StrongShrinkageGivesEveryActionThePooledShape) {
  // With a huge ridge and pooled shrinkage, actions differ only in their (unpenalized)
  // intercepts; without pooling the slopes shrink to 0 instead.
  FqiData d = grid_data();
  const Eigen::Index m = d.phi.rows();
  d.phi.conservativeResize(m, Grid::states + 1);
  d.phi_next.conservativeResize(m, Grid::states + 1);
  d.phi.rightCols(Grid::states) = grid_data().phi;
  d.phi_next.rightCols(Grid::states) = grid_data().phi_next;
  d.phi.col(0).setOnes();
  d.phi_next.col(0).setOnes();
  FqiOptions o;
  o.ridge = 1e6;
  o.holdout_fraction = 0.0;
  o.max_iterations = 20;
  o.goal_radial_init = false;
  o.cross_fit = false;
  const FqiResult pooled = fitted_q_iteration(d, o);
  const Eigen::MatrixXd slopes = pooled.theta.bottomRows(Grid::states);
  for (int a = 1; a < Grid::actions; ++a) EXPECT_LT((slopes.col(a) - slopes.col(0)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_GT(slopes.col(0).cwiseAbs().maxCoeff(), 1e-2);  // a real shape, not 0
  o.pooled_shrinkage = false;
  const FqiResult zero = fitted_q_iteration(d, o);
  EXPECT_LT(zero.theta.bottomRows(Grid::states).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Fqi, ConvergenceIsMeasuredOnTheValuesAtNextStates) {
  FqiOptions o = exact_options();
  o.tolerance = 1e-6;
  const FqiResult r = fitted_q_iteration(grid_data(), o);
  ASSERT_TRUE(r.converged);
  EXPECT_LT(r.history.back().value_delta, 1e-6);
  EXPECT_GE(r.history.front().value_delta, 1e-6);
  // Capped before convergence: the tail average of the last iterates.
  o.max_iterations = 5;
  o.average_last = 3;
  const FqiResult capped = fitted_q_iteration(grid_data(), o);
  EXPECT_FALSE(capped.converged);
  EXPECT_TRUE(capped.averaged);
}

// The time model is fitted Q evaluation of the hop times under the greedy policy: on the grid
// world with one-hot features and exact data it must equal the expected number of steps to a
// terminal state, solved exactly from the MDP's linear equations.
TEST(Fqi, TimeModelIsTheExpectedTimeToTheEnd) {
  auto policy = [](int s) { return s % Grid::n == Grid::n - 1 ? 1 : 0; };  // right, then up the wall
  Eigen::MatrixXd theta = Eigen::MatrixXd::Zero(Grid::states, Grid::actions);
  for (int s = 0; s < Grid::states; ++s) theta(s, policy(s)) = 1.0;
  // T = 1 + P T over the non-terminal states, with P the policy's transition matrix.
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(Grid::states, Grid::states);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(Grid::states);
  for (int s = 0; s < Grid::states; ++s) {
    if (Grid::terminal(s)) continue;
    b(s) = 1.0;
    for (const auto& [t, p] : Grid::outcomes(s, policy(s))) {
      if (!Grid::terminal(t)) A(s, t) -= p;
    }
  }
  const Eigen::VectorXd exact = A.partialPivLu().solve(b);
  FqiData d = grid_data();
  const Eigen::VectorXd hop_time = Eigen::VectorXd::Constant(d.phi.rows(), 2.0);  // 2 s per step
  const Eigen::MatrixXd beta = fit_time_to_end(std::move(d), hop_time, theta, 10.0, 1e4, exact_options());
  double worst = 0.0;
  for (int s = 0; s < Grid::states; ++s) {
    if (!Grid::terminal(s)) worst = std::max(worst, std::abs(beta(s, policy(s)) - 2.0 * exact(s)));
  }
  EXPECT_LT(worst, 1e-3) << "exact time from the corner " << 2.0 * exact(0) << " s";
  EXPECT_GT(exact(0), 8.0);  // the corner is at least 8 moves from the goal: a non-trivial check
  // The horizon caps it.
  const Eigen::MatrixXd capped = fit_time_to_end(grid_data(), hop_time, theta, 10.0, 5.0, exact_options());
  EXPECT_LE(capped.maxCoeff(), 5.0 + 2.0 + 1e-9);
  EXPECT_THROW(fit_time_to_end(grid_data(), Eigen::VectorXd::Constant(3, 1.0), theta, 10.0, 1e4, exact_options()), InputError);
}

// LSPI on exact data with one-hot features is exact policy iteration: it must end at the optimal
// policy and its Q, i.e. value iteration's (whose clamps are inactive on this grid world).
TEST(Fqi, LspiIsPolicyIterationOnExactData) {
  FqiOptions o = exact_options();
  o.method = FqiOptions::Method::lspi;
  o.max_iterations = 50;
  o.tolerance = 1e-12;  // until no next state changes its action
  FqiData d = grid_data();
  const double gamma = d.gamma;
  const FqiResult r = least_squares_policy_iteration(std::move(d), o);
  ASSERT_TRUE(r.converged) << r.history.size() << " iterations";
  EXPECT_LT(r.history.size(), 20u);  // policy iteration converges in few steps
  const Eigen::MatrixXd exact = value_iteration(gamma);
  double worst = 0.0;
  for (int s = 0; s < Grid::states; ++s) {
    if (!Grid::terminal(s)) worst = std::max(worst, (r.theta.row(s) - exact.row(s)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-6);
  FqiData bad = grid_data();
  bad.next_action = Eigen::VectorXi::Zero(bad.phi.rows());
  EXPECT_THROW(least_squares_policy_iteration(std::move(bad), o), InputError);
}

// The kernel averager with one-hot weights (each state its own centre) and no shrinkage is
// tabular FQI: exact value iteration on exact data. Features that are not weights are refused.
TEST(Fqi, KernelAveragerWithOneHotWeightsIsValueIteration) {
  FqiOptions o = exact_options();
  o.method = FqiOptions::Method::averager;
  FqiData d = grid_data();
  const double gamma = d.gamma;
  const FqiResult r = fitted_q_iteration(std::move(d), o);
  ASSERT_TRUE(r.converged);
  const Eigen::MatrixXd exact = value_iteration(gamma);
  double worst = 0.0;
  for (int s = 0; s < Grid::states; ++s) {
    if (!Grid::terminal(s)) worst = std::max(worst, (r.theta.row(s) - exact.row(s)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-6);
  // Strong shrinkage leaves every action the mean over actions at each centre; moderate shrinkage
  // still converges (a contraction whatever the ridge) to something between.
  o.ridge = 1e9;
  const FqiResult pooled = fitted_q_iteration(grid_data(), o);
  ASSERT_TRUE(pooled.converged);
  for (int s = 0; s < Grid::states; ++s) {
    if (!Grid::terminal(s)) {
      EXPECT_LT(pooled.theta.row(s).maxCoeff() - pooled.theta.row(s).minCoeff(), 1e-6);
    }
  }
  o.ridge = 1.0;
  EXPECT_TRUE(fitted_q_iteration(grid_data(), o).converged);
  FqiData bad = grid_data();
  bad.phi *= 2.0;  // rows sum to 2
  EXPECT_THROW(fitted_q_iteration(std::move(bad), o), InputError);
}

namespace {

/// Random kernel-like weights: an intercept column, then `centres` columns of which each row
/// weighs three (exact zeros elsewhere), summing to 1.
Eigen::MatrixXd sparse_weights(Eigen::Index n, int centres, std::mt19937& rng) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, centres + 1);
  m.col(0).setOnes();
  std::uniform_int_distribution<int> centre(1, centres);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) m(i, centre(rng)) += u(rng);
    m.row(i).tail(centres) /= m.row(i).tail(centres).sum();
  }
  return m;
}

/// Each row's fold as FqiOptions documents it (hold-out hash, then fold hash); -1: held out.
std::vector<int> reference_folds(Eigen::Index n, const FqiOptions& o) {
  std::vector<int> fold(static_cast<std::size_t>(n), -1);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (held_out(o, i)) continue;
    fold[static_cast<std::size_t>(i)] = o.cross_fit ? static_cast<int>(core::mix64(core::mix64(o.holdout_seed ^ 0xf01dULL) ^ static_cast<std::uint64_t>(i)) & 1U) : 0;
  }
  return fold;
}

/// The targets r + γ clamp(v) of every row, row by row, from the folds' fits w (one F × A each):
/// v is the fixed next action's mean value (FQE), a training row's a* from its own fold valued
/// by the other's, a held-out row's greedy value of the mean fit — as FqiOptions documents them.
Eigen::VectorXd reference_targets(const FqiData& d, const std::vector<Eigen::MatrixXd>& w, const std::vector<int>& fold) {
  const Eigen::Index n = d.phi.rows();
  const auto folds = static_cast<int>(w.size());
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double v = 0.0;
    if (!d.terminal(i)) {
      std::vector<Eigen::RowVectorXd> q;
      for (const auto& wk : w) q.emplace_back(d.phi_next.row(i) * wk);
      const int k = fold[static_cast<std::size_t>(i)];
      if (d.next_action.size() > 0) {
        for (const auto& qk : q) v += qk(d.next_action(i)) / folds;
      } else if (k >= 0) {
        Eigen::Index a = 0;
        q[static_cast<std::size_t>(k)].maxCoeff(&a);
        v = q[static_cast<std::size_t>(folds == 2 ? 1 - k : k)](a);
      } else {
        Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(d.actions);
        for (const auto& qk : q) mean += qk / folds;
        v = mean.maxCoeff();
      }
    }
    y(i) = d.reward(i) + d.gamma * std::clamp(v, d.value_min, d.value_max);
  }
  return y;
}

/// The fit on one thread and on two (for the checks that the result does not depend on them).
std::pair<FqiResult, FqiResult> on_one_and_two_threads(const FqiData& d, const FqiOptions& o) {
  std::pair<FqiResult, FqiResult> r;
  {
    const tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    r.first = fitted_q_iteration(d, o);
  }
  {
    const tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    r.second = fitted_q_iteration(d, o);
  }
  return r;
}

/// The averager written densely, as fqi.cpp had it until 0.8: the reference the sparse rows must
/// reproduce (fold hash and hold-out as FqiOptions documents them).
Eigen::MatrixXd dense_averager(const FqiData& d, const FqiOptions& o) {
  const Eigen::Index n = d.phi.rows(), f = d.phi.cols();
  const int a_count = d.actions, folds = o.cross_fit ? 2 : 1;
  const std::vector<int> fold = reference_folds(n, o);
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(f, 1e300), hi = Eigen::VectorXd::Constant(f, -1e300);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (fold[static_cast<std::size_t>(i)] < 0) continue;
    lo = lo.cwiseMin(d.phi.row(i).transpose());
    hi = hi.cwiseMax(d.phi.row(i).transpose());
  }
  const Eigen::VectorXd w8 = ((hi.array() > lo.array()) || (hi.array() == 0.0)).cast<double>().matrix();
  const double weights = std::max((hi.array() > lo.array()).cast<double>().sum(), 1.0);
  std::vector<Eigen::MatrixXd> w(static_cast<std::size_t>(folds), Eigen::MatrixXd::Zero(f, a_count));
  Eigen::MatrixXd mass = Eigen::MatrixXd::Zero(f, folds * a_count);
  Eigen::VectorXd total = Eigen::VectorXd::Zero(f), init = Eigen::VectorXd::Zero(f);
  Eigen::VectorXi len = Eigen::VectorXi::Zero(folds * a_count);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int k = fold[static_cast<std::size_t>(i)];
    if (k < 0) continue;
    mass.col(k * a_count + d.action(i)) += d.phi.row(i).transpose().cwiseProduct(w8);
    ++len(k * a_count + d.action(i));
    total += d.phi.row(i).transpose().cwiseProduct(w8);
    if (d.initial_value.size() > 0) init += d.phi.row(i).transpose().cwiseProduct(w8) * d.initial_value(i);
  }
  if (o.goal_radial_init && d.initial_value.size() > 0) {
    for (auto& wk : w) wk.colwise() = (total.array() > 0.0).select(init.array() / total.array(), 0.0).matrix();
  }
  for (int it = 0; it < o.max_iterations; ++it) {
    const Eigen::VectorXd y = reference_targets(d, w, fold);
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(f, folds * a_count);
    for (Eigen::Index i = 0; i < n; ++i) {
      const int k = fold[static_cast<std::size_t>(i)];
      if (k >= 0) rhs.col(k * a_count + d.action(i)) += d.phi.row(i).transpose().cwiseProduct(w8) * y(i);
    }
    for (int k = 0; k < folds; ++k) {
      const Eigen::VectorXd pool = (mass.middleCols(k * a_count, a_count).rowwise().sum().array() > 0.0)
                                       .select(rhs.middleCols(k * a_count, a_count).rowwise().sum().array() /
                                                   mass.middleCols(k * a_count, a_count).rowwise().sum().array(),
                                               0.0)
                                       .matrix();
      for (int a = 0; a < a_count; ++a) {
        const int j = k * a_count + a;
        const double m = o.ridge * len(j) / weights;
        const Eigen::ArrayXd den = mass.col(j).array() + m;
        w[static_cast<std::size_t>(k)].col(a) = (den > 0.0).select((rhs.col(j).array() + m * pool.array()) / den, pool.array()).matrix().cwiseProduct(w8);
      }
    }
  }
  Eigen::MatrixXd theta = Eigen::MatrixXd::Zero(f, a_count);
  for (const auto& wk : w) theta += wk / folds;
  return theta;
}

}  // namespace

// The averager on compressed rows of the non-zero weights equals the dense weighted means, with
// an intercept column, a hold-out, one or two folds, control or evaluation (FQE), from a smart
// start — and does not depend on the thread count.
TEST(Fqi, KernelAveragerOnSparseRowsMatchesTheDenseReference) {
  std::mt19937 rng(5);
  constexpr Eigen::Index n = 6000;  // more than one 4096-row block
  FqiData d;
  d.phi = sparse_weights(n, 40, rng);
  d.phi_next = sparse_weights(n, 40, rng);
  d.actions = 5;
  d.action.resize(n);
  d.reward.resize(n);
  d.terminal.resize(n);
  d.initial_value.resize(n);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    d.action(i) = static_cast<int>(i % 5);
    const double x = u(rng);
    d.terminal(i) = x < 0.05 ? 1 : 0;
    d.reward(i) = -0.1 * u(rng) + (x < 0.03 ? 1.0 : x < 0.05 ? -1.0 : 0.0);
    d.initial_value(i) = u(rng);
  }
  d.gamma = 0.95;
  d.value_min = -3.0;
  FqiOptions o;
  o.method = FqiOptions::Method::averager;
  o.standardize = o.pooled_shrinkage = false;
  o.ridge = 0.3;
  o.max_iterations = 12;
  o.tolerance = 1e-300;
  o.average_last = 1;
  for (const bool cross : {false, true}) {
    for (const bool evaluation : {false, true}) {
      o.cross_fit = cross;
      FqiData e = d;
      if (evaluation) {
        e.next_action = Eigen::VectorXi::NullaryExpr(n, [](Eigen::Index i) { return static_cast<int>((i * 7) % 5); });
      }
      const Eigen::MatrixXd reference = dense_averager(e, o);
      const auto [one, two] = on_one_and_two_threads(e, o);
      EXPECT_LT((one.theta - reference).cwiseAbs().maxCoeff(), 1e-10) << "cross " << cross << " evaluation " << evaluation;
      EXPECT_TRUE(one.theta == two.theta) << "cross " << cross << " evaluation " << evaluation;
      EXPECT_EQ(one.theta.row(0).cwiseAbs().maxCoeff(), 0.0);  // the intercept is no weight
    }
  }
}

namespace {

/// Least-squares FQI written densely, row by row (unstandardized, no pooled shrinkage, ridge
/// toward 0, from zero, last iterate): the reference for fitted_q_iteration's blocked bootstrap,
/// which (since 0.17) forms only the own fold's Q for a cross-fitted training row.
Eigen::MatrixXd dense_fqi(const FqiData& d, const FqiOptions& o) {
  const Eigen::Index n = d.phi.rows(), f = d.phi.cols();
  const int a_count = d.actions, folds = o.cross_fit ? 2 : 1;
  const std::vector<int> fold = reference_folds(n, o);
  std::vector<Eigen::MatrixXd> w(static_cast<std::size_t>(folds), Eigen::MatrixXd::Zero(f, a_count));
  for (int it = 0; it < o.max_iterations; ++it) {
    const Eigen::VectorXd y = reference_targets(d, w, fold);
    for (int k = 0; k < folds; ++k) {
      for (int a = 0; a < a_count; ++a) {
        Eigen::MatrixXd G = Eigen::MatrixXd::Zero(f, f);
        Eigen::VectorXd b = Eigen::VectorXd::Zero(f);
        double rows = 0.0;
        for (Eigen::Index i = 0; i < n; ++i) {
          if (fold[static_cast<std::size_t>(i)] != k || d.action(i) != a) continue;
          G += d.phi.row(i).transpose() * d.phi.row(i);
          b += d.phi.row(i).transpose() * y(i);
          rows += 1.0;
        }
        G.diagonal().array() += o.ridge * std::max(rows, 1.0);
        w[static_cast<std::size_t>(k)].col(a) = G.ldlt().solve(b);
      }
    }
  }
  Eigen::MatrixXd theta = Eigen::MatrixXd::Zero(f, a_count);
  for (const auto& wk : w) theta += wk / folds;
  return theta;
}

}  // namespace

// The blocked bootstrap (row blocks split at the folds' edges; the own fold's Q by one product,
// the other fold's value at a* by one dot product) equals the row-by-row reference, with one or
// two folds and a hold-out over several 4096-row blocks, whatever the thread count.
TEST(Fqi, CrossFittedBootstrapMatchesTheDenseReference) {
  std::mt19937 rng(9);
  constexpr Eigen::Index n = 20000;  // several 4096-row blocks within each fold, a partial one at each edge
  FqiData d;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  d.phi = Eigen::MatrixXd::NullaryExpr(n, 6, [&] { return u(rng); });
  d.phi.col(0).setOnes();
  d.phi_next = Eigen::MatrixXd::NullaryExpr(n, 6, [&] { return u(rng); });
  d.phi_next.col(0).setOnes();
  d.actions = 4;
  d.action.resize(n);
  d.reward.resize(n);
  d.terminal.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    d.action(i) = static_cast<int>(rng() % 4);
    const double x = u(rng);
    d.terminal(i) = x < 0.05 ? 1 : 0;
    d.reward(i) = -0.1 * u(rng) + (x < 0.03 ? 1.0 : x < 0.05 ? -1.0 : 0.0);
  }
  d.gamma = 0.9;
  d.value_min = -2.0;
  FqiOptions o;
  o.standardize = o.pooled_shrinkage = o.goal_radial_init = false;
  o.ridge = 0.05;
  o.max_iterations = 8;
  o.tolerance = 1e-300;
  o.average_last = 1;
  for (const bool cross : {false, true}) {
    o.cross_fit = cross;
    const Eigen::MatrixXd reference = dense_fqi(d, o);
    const auto [one, two] = on_one_and_two_threads(d, o);
    ASSERT_EQ(one.history.size(), 8U);
    EXPECT_LT((one.theta - reference).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, reference.cwiseAbs().maxCoeff())) << "cross " << cross;
    EXPECT_TRUE(one.theta == two.theta) << "cross " << cross;
  }
}

// A warm start (FqiData::start_theta, since 0.17; the risk search's retrains) from a fixed point
// stays there: the robust learner with standardization and an intercept (start θ taken back into
// the fit's coordinates) and the averager both converge at their first iteration to the same θ.
// From a θ that is not one, the fit still reaches it; LSPI and a start of the wrong shape are
// refused.
TEST(Fqi, WarmStartFromAFixedPointStaysThere) {
  // One-hot states behind an intercept, and a column of each state's x (without it the balanced
  // one-hot columns' means would cancel in the intercept's shift, and its inverse go untested).
  FqiData base = with_intercept(grid_data());
  auto with_x = [](Eigen::MatrixXd& m) {
    Eigen::VectorXd x(m.rows());
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      Eigen::Index s = 0;
      m.row(i).tail(Grid::states).maxCoeff(&s);
      x(i) = static_cast<double>(s % Grid::n) / 4.0;
    }
    m.conservativeResize(Eigen::NoChange, m.cols() + 1);
    m.col(m.cols() - 1) = x;
  };
  with_x(base.phi);
  with_x(base.phi_next);
  FqiOptions o = standardized_options();
  o.max_iterations = 2000;
  o.tolerance = 1e-10;
  const FqiResult cold = fitted_q_iteration(base, o);
  ASSERT_TRUE(cold.converged);
  FqiData warm = base;
  warm.start_theta = cold.theta;
  const FqiResult again = fitted_q_iteration(warm, o);
  EXPECT_TRUE(again.converged);
  EXPECT_EQ(again.history.size(), 1U);
  EXPECT_LT((again.initial_theta - cold.theta).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((again.theta - cold.theta).cwiseAbs().maxCoeff(), 1e-7);
  // From a perturbed start: more iterations, the same fixed point.
  warm.start_theta = cold.theta + Eigen::MatrixXd::Constant(cold.theta.rows(), cold.theta.cols(), 0.2);
  const FqiResult moved = fitted_q_iteration(warm, o);
  EXPECT_TRUE(moved.converged);
  EXPECT_GT(moved.history.size(), 1U);
  EXPECT_LT((moved.theta - cold.theta).cwiseAbs().maxCoeff(), 1e-6);

  // The averager on one-hot weights (grid_data's features are a partition of unity).
  FqiOptions a;
  a.method = FqiOptions::Method::averager;
  a.standardize = a.pooled_shrinkage = a.cross_fit = false;
  a.ridge = 0.1;
  a.holdout_fraction = 0.0;
  a.goal_radial_init = false;
  a.max_iterations = 2000;
  a.tolerance = 1e-10;
  const FqiData grid = grid_data();
  const FqiResult averaged = fitted_q_iteration(grid, a);
  ASSERT_TRUE(averaged.converged);
  FqiData warm_grid = grid;
  warm_grid.start_theta = averaged.theta;
  const FqiResult averaged_again = fitted_q_iteration(warm_grid, a);
  EXPECT_EQ(averaged_again.history.size(), 1U);
  EXPECT_LT((averaged_again.theta - averaged.theta).cwiseAbs().maxCoeff(), 1e-8);

  FqiOptions lspi = o;
  lspi.method = FqiOptions::Method::lspi;
  EXPECT_THROW(least_squares_policy_iteration(warm, lspi), InputError);
  warm.start_theta = Eigen::MatrixXd::Zero(3, 4);
  EXPECT_THROW(fitted_q_iteration(warm, o), InputError);
}
