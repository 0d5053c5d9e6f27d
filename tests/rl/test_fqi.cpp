#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>

#include <array>
#include <cmath>

#include "hopnav/core/error.hpp"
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
  o.ridge = 0.0;
  o.holdout_fraction = 0.0;
  o.tolerance = 1e-9;
  o.max_iterations = 5000;
  o.goal_radial_init = false;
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
