// Fitted Q-iteration. Written on Eigen + TBB: the algorithm is a few dense products and
// per-action least-squares solves, which no library offers as such.
#include "hopnav/rl/fqi.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <tbb/parallel_for.h>

#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"

namespace hopnav::rl {
namespace {

constexpr Eigen::Index kBlock = 4096;  // rows per task of the target product

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void validate(const FqiData& d, const FqiOptions& o) {
  const Eigen::Index n = d.phi.rows();
  if (n == 0) throw InputError("fqi", "no transitions to learn from");
  if (d.phi_next.rows() != n || d.phi_next.cols() != d.phi.cols() || d.action.size() != n || d.reward.size() != n || d.terminal.size() != n ||
      (d.initial_value.size() != 0 && d.initial_value.size() != n)) {
    throw InputError("fqi", "features, actions, rewards and terminal flags differ in length");
  }
  if (d.actions < 1 || d.action.minCoeff() < 0 || d.action.maxCoeff() >= d.actions) throw InputError("fqi", "action index out of range");
  if (!(d.gamma > 0.0 && d.gamma < 1.0)) throw InputError("fqi", "gamma must lie in (0, 1)");
  if (!(d.value_max > 0.0) || !std::isfinite(d.value_max)) throw InputError("fqi", "value_max must be positive");
  if (!d.phi.allFinite() || !d.phi_next.allFinite() || !d.reward.allFinite() || !d.initial_value.allFinite()) {
    throw InputError("fqi", "non-finite features or rewards");
  }
  if (o.max_iterations < 1 || !(o.tolerance > 0.0) || !(o.ridge >= 0.0) || !(o.holdout_fraction >= 0.0 && o.holdout_fraction < 1.0)) {
    throw InputError("fqi", "bad options (iterations ≥ 1, tolerance > 0, ridge ≥ 0, holdout in [0, 1))");
  }
}

template <class M>
M gather_rows(const M& m, const std::vector<Eigen::Index>& order) {
  M out(static_cast<Eigen::Index>(order.size()), m.cols());
  tbb::parallel_for(Eigen::Index{0}, static_cast<Eigen::Index>(order.size()),
                    [&](Eigen::Index i) { out.row(i) = m.row(order[static_cast<std::size_t>(i)]); });
  return out;
}

/// Rows grouped by (held out, action): training rows of action a are [begin[a], begin[a+1]),
/// held-out rows of action a are [begin[A + a], begin[A + a + 1]).
struct Groups {
  std::vector<Eigen::Index> begin;
  [[nodiscard]] Eigen::Index first(int g) const { return begin[static_cast<std::size_t>(g)]; }
  [[nodiscard]] Eigen::Index count(int g) const { return begin[static_cast<std::size_t>(g) + 1] - begin[static_cast<std::size_t>(g)]; }
};

Groups group_rows(FqiData& d, const FqiOptions& o) {
  const Eigen::Index n = d.phi.rows();
  const int a_count = d.actions;
  std::vector<int> key(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) key[static_cast<std::size_t>(i)] = d.action(i) + (held_out(o, i) ? a_count : 0);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index x, Eigen::Index y) { return key[static_cast<std::size_t>(x)] < key[static_cast<std::size_t>(y)]; });
  Groups g;
  g.begin.assign(static_cast<std::size_t>(2 * a_count + 1), 0);
  for (const int k : key) ++g.begin[static_cast<std::size_t>(k) + 1];
  std::partial_sum(g.begin.begin(), g.begin.end(), g.begin.begin());
  d.phi = gather_rows(d.phi, order);
  d.phi_next = gather_rows(d.phi_next, order);
  d.action = gather_rows(d.action, order);
  d.reward = gather_rows(d.reward, order);
  d.terminal = gather_rows(d.terminal, order);
  if (d.initial_value.size() > 0) d.initial_value = gather_rows(d.initial_value, order);
  return g;
}

}  // namespace

bool held_out(const FqiOptions& options, std::int64_t row) {
  const std::uint64_t h = core::mix64(options.holdout_seed ^ core::mix64(static_cast<std::uint64_t>(row)));
  return static_cast<double>(h >> 11) * 0x1.0p-53 < options.holdout_fraction;
}

void greedy(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& theta, Eigen::VectorXd& value, Eigen::VectorXi& best_action) {
  if (phi.cols() != theta.rows()) throw InputError("policy", "feature count differs from the policy's");
  const Eigen::Index n = phi.rows();
  value.resize(n);
  best_action.resize(n);
  tbb::parallel_for(Eigen::Index{0}, (n + kBlock - 1) / kBlock, [&](Eigen::Index b) {
    const Eigen::Index r0 = b * kBlock, len = std::min(kBlock, n - r0);
    const Eigen::MatrixXd q = phi.middleRows(r0, len) * theta;
    for (Eigen::Index i = 0; i < len; ++i) {
      Eigen::Index a = 0;
      const double best = q.row(i).maxCoeff(&a);
      value(r0 + i) = std::max(0.0, best);
      best_action(r0 + i) = static_cast<int>(a);
    }
  });
}

FqiResult fitted_q_iteration(FqiData d, const FqiOptions& o, const FqiCallback& callback) {
  validate(d, o);
  const auto t0 = std::chrono::steady_clock::now();
  const Groups g = group_rows(d, o);
  const Eigen::Index n = d.phi.rows(), f = d.phi.cols();
  const int a_count = d.actions;
  const Eigen::Index train_rows = g.first(a_count);
  if (train_rows == 0) throw InputError("fqi", "every sample is held out");

  // One Gram matrix per action, factored once (LDLT: robust to a semidefinite Gram when ridge = 0).
  std::vector<Eigen::MatrixXd> gram(static_cast<std::size_t>(a_count));
  std::vector<Eigen::LDLT<Eigen::MatrixXd>> factor(static_cast<std::size_t>(a_count));
  tbb::parallel_for(0, a_count, [&](int a) {
    const auto rows = d.phi.middleRows(g.first(a), g.count(a));
    Eigen::MatrixXd& G = gram[static_cast<std::size_t>(a)];
    G = Eigen::MatrixXd::Zero(f, f);
    G.selfadjointView<Eigen::Lower>().rankUpdate(rows.transpose());
    G.triangularView<Eigen::StrictlyUpper>() = G.transpose();
    Eigen::MatrixXd R = G;
    R.diagonal().array() += o.ridge * static_cast<double>(std::max<Eigen::Index>(g.count(a), 1));
    factor[static_cast<std::size_t>(a)].compute(R);
  });

  FqiResult result;
  result.theta = Eigen::MatrixXd::Zero(f, a_count);
  if (o.goal_radial_init && d.initial_value.size() == n) {
    // Least-squares fit of the initial value over every action's training rows.
    Eigen::MatrixXd pooled = Eigen::MatrixXd::Zero(f, f);
    for (const auto& G : gram) pooled += G;
    pooled.diagonal().array() += o.ridge * static_cast<double>(train_rows);
    const Eigen::VectorXd rhs = d.phi.topRows(train_rows).transpose() * d.initial_value.head(train_rows);
    const Eigen::VectorXd theta0 = pooled.ldlt().solve(rhs);
    result.theta.colwise() = theta0;
  }
  gram.clear();
  result.initial_theta = result.theta;
  result.setup_seconds = seconds_since(t0);

  Eigen::VectorXd y(n);
  Eigen::MatrixXd next_theta(f, a_count);
  std::vector<double> train_sq(static_cast<std::size_t>(a_count)), hold_sq(static_cast<std::size_t>(a_count));
  const Eigen::Index hold_rows = n - train_rows;
  for (int it = 1; it <= o.max_iterations; ++it) {
    const auto ti = std::chrono::steady_clock::now();
    // Targets for every sample, a block of rows per task: one product gives all actions' Q(s', ·).
    tbb::parallel_for(Eigen::Index{0}, (n + kBlock - 1) / kBlock, [&](Eigen::Index b) {
      const Eigen::Index r0 = b * kBlock, len = std::min(kBlock, n - r0);
      const Eigen::MatrixXd q = d.phi_next.middleRows(r0, len) * result.theta;
      for (Eigen::Index i = 0; i < len; ++i) {
        const Eigen::Index r = r0 + i;
        y(r) = d.reward(r) + (d.terminal(r) ? 0.0 : d.gamma * std::clamp(q.row(i).maxCoeff(), 0.0, d.value_max));
      }
    });
    tbb::parallel_for(0, a_count, [&](int a) {
      const auto s = static_cast<std::size_t>(a);
      const Eigen::Index r0 = g.first(a), len = g.count(a);
      next_theta.col(a) = factor[s].solve(d.phi.middleRows(r0, len).transpose() * y.segment(r0, len));
      train_sq[s] = (d.phi.middleRows(r0, len) * next_theta.col(a) - y.segment(r0, len)).squaredNorm();
      const Eigen::Index h0 = g.first(a_count + a), hlen = g.count(a_count + a);
      hold_sq[s] = hlen > 0 ? (d.phi.middleRows(h0, hlen) * next_theta.col(a) - y.segment(h0, hlen)).squaredNorm() : 0.0;
    });
    FqiIteration stats;
    stats.iteration = it;
    stats.max_delta = (next_theta - result.theta).colwise().norm().maxCoeff();
    // Summed in action order, so the figures do not depend on the scheduling.
    double train_total = 0.0, hold_total = 0.0;
    for (int a = 0; a < a_count; ++a) {
      train_total += train_sq[static_cast<std::size_t>(a)];
      hold_total += hold_sq[static_cast<std::size_t>(a)];
    }
    stats.train_residual = std::sqrt(train_total / static_cast<double>(train_rows));
    stats.holdout_residual = hold_rows > 0 ? std::sqrt(hold_total / static_cast<double>(hold_rows)) : std::numeric_limits<double>::quiet_NaN();
    result.theta.swap(next_theta);
    stats.seconds = seconds_since(ti);
    result.history.push_back(stats);
    if (!std::isfinite(stats.max_delta)) throw InternalError("fqi: the iteration diverged (non-finite parameters)");
    const bool go_on = !callback || callback(stats, result.theta);
    if (stats.max_delta < o.tolerance) {
      result.converged = true;
      break;
    }
    if (!go_on) break;
  }
  return result;
}

}  // namespace hopnav::rl
