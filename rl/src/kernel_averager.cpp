// The kernel averager of fitted_q_iteration (FqiOptions::Method::averager) on sparse weights.
// The geodesic kernel's weights vanish beyond three bandwidths, so a row has a few dozen
// non-zero weights of hundreds: the averager's sums and values touch only those. Written by
// hand: a compressed-row store and the per-centre weighted means are a few loops, and Eigen's
// sparse products would sum in an order that depends on nothing we control less than these do.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <tbb/parallel_for.h>

#include "fqi_rows.hpp"
#include "hopnav/core/error.hpp"

namespace hopnav::rl::detail {
namespace {

/// Rows of a dense feature matrix in a given order, weight columns only, as compressed rows.
struct SparseRows {
  std::vector<Eigen::Index> start;  // row r's entries: [start[r], start[r + 1])
  std::vector<int> col;
  std::vector<double> val;

  /// Σ_j m(r, j) x(j, ·) into out (a row of length x.cols()).
  template <class Out>
  void row_times(Eigen::Index r, const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& x, Out&& out) const {
    out.setZero();
    for (Eigen::Index e = start[static_cast<std::size_t>(r)]; e < start[static_cast<std::size_t>(r) + 1]; ++e) {
      out += val[static_cast<std::size_t>(e)] * x.row(col[static_cast<std::size_t>(e)]);
    }
  }
  /// Σ_j m(r, j) x(j) for one column x.
  [[nodiscard]] double row_dot(Eigen::Index r, const Eigen::Ref<const Eigen::VectorXd>& x) const {
    double s = 0.0;
    for (Eigen::Index e = start[static_cast<std::size_t>(r)]; e < start[static_cast<std::size_t>(r) + 1]; ++e) {
      s += val[static_cast<std::size_t>(e)] * x(col[static_cast<std::size_t>(e)]);
    }
    return s;
  }
};

/// The rows `order` of m (column-major, N × F), columns where is_weight, with `skip` rows left empty.
SparseRows sparse_rows(const Eigen::MatrixXd& m, const std::vector<Eigen::Index>& order, const Eigen::VectorXd& is_weight,
                       const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>* skip) {
  const Eigen::Index n = m.rows(), f = m.cols();
  // Scanned in blocks of consecutive rows, column by column (m is column-major): counted, then
  // written where each row goes.
  constexpr Eigen::Index kScan = 256;
  const Eigen::Index blocks = (n + kScan - 1) / kScan;
  auto for_entries = [&](Eigen::Index b, auto&& visit) {
    const Eigen::Index r0 = b * kScan, len = std::min(kScan, n - r0);
    for (Eigen::Index j = 0; j < f; ++j) {
      if (is_weight(j) == 0.0) continue;
      for (Eigen::Index i = r0; i < r0 + len; ++i) {
        if (m(i, j) != 0.0 && !(skip && (*skip)(i))) visit(i, j);
      }
    }
  };
  std::vector<Eigen::Index> count(static_cast<std::size_t>(n), 0);
  tbb::parallel_for(Eigen::Index{0}, blocks, [&](Eigen::Index b) { for_entries(b, [&](Eigen::Index i, Eigen::Index) { ++count[static_cast<std::size_t>(i)]; }); });
  SparseRows s;
  s.start.assign(order.size() + 1, 0);
  std::vector<Eigen::Index> cursor(static_cast<std::size_t>(n));  // where row i's next entry goes
  for (std::size_t r = 0; r < order.size(); ++r) {
    cursor[static_cast<std::size_t>(order[r])] = s.start[r];
    s.start[r + 1] = s.start[r] + count[static_cast<std::size_t>(order[r])];
  }
  s.col.resize(static_cast<std::size_t>(s.start.back()));
  s.val.resize(s.col.size());
  tbb::parallel_for(Eigen::Index{0}, blocks, [&](Eigen::Index b) {
    for_entries(b, [&](Eigen::Index i, Eigen::Index j) {
      const auto e = static_cast<std::size_t>(cursor[static_cast<std::size_t>(i)]++);
      s.col[e] = static_cast<int>(j);
      s.val[e] = m(i, j);
    });
  });
  return s;
}

template <class V>
V gather(const V& v, const std::vector<Eigen::Index>& order) {
  V out(static_cast<Eigen::Index>(order.size()));
  for (std::size_t r = 0; r < order.size(); ++r) out(static_cast<Eigen::Index>(r)) = v(order[r]);
  return out;
}

}  // namespace

FqiResult kernel_averager_iteration(const FqiData& d, const FqiOptions& o, const FqiCallback& callback) {
  const auto t0 = std::chrono::steady_clock::now();
  const Groups g = group_order(d, o);
  const Eigen::Index n = d.phi.rows(), f = d.phi.cols();
  const int a_count = d.actions, folds = g.folds, fits = folds * a_count;
  const Eigen::Index train_rows = g.train_rows();
  if (train_rows == 0) throw InputError("fqi", "every sample is held out");

  // The weight columns: every column but a constant non-zero one (the intercept). A centre no
  // training state reaches (a fine one inside a goal, whose starts are dropped) is still a weight
  // of the states that do reach it — a held-out row or a next state — and keeps its share of
  // their sum. The pseudo-count's share per centre counts only the reached ones.
  Eigen::VectorXd is_weight = Eigen::VectorXd::Zero(f), reached_col = Eigen::VectorXd::Zero(f);
  std::vector<std::uint8_t> in_training(static_cast<std::size_t>(n), 0);
  for (Eigen::Index r = 0; r < train_rows; ++r) in_training[static_cast<std::size_t>(g.order[static_cast<std::size_t>(r)])] = 1;
  tbb::parallel_for(Eigen::Index{0}, f, [&](Eigen::Index j) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!in_training[static_cast<std::size_t>(i)]) continue;
      lo = std::min(lo, d.phi(i, j));
      hi = std::max(hi, d.phi(i, j));
    }
    is_weight(j) = hi > lo || hi == 0.0 ? 1.0 : 0.0;
    reached_col(j) = hi > lo ? 1.0 : 0.0;
  });
  const double reached = reached_col.sum();
  {
    const Eigen::VectorXd sum = d.phi * is_weight, sum_next = d.phi_next * is_weight;
    // (The next states of terminal rows are never valued.)
    const Eigen::ArrayXd next_off = (sum_next.array() - 1.0).abs() * (1.0 - d.terminal.cast<double>().array());
    if (d.phi.minCoeff() < 0.0 || d.phi_next.minCoeff() < 0.0 || (sum.array() - 1.0).abs().maxCoeff() > 1e-6 || next_off.maxCoeff() > 1e-6) {
      throw InputError("fqi", "the kernel averager needs weights: non-negative features summing to 1 per row (geodesic-kernel:M alone)");
    }
  }
  const double weights = std::max(reached, 1.0);
  const SparseRows phi = sparse_rows(d.phi, g.order, is_weight, nullptr);
  const SparseRows next = sparse_rows(d.phi_next, g.order, is_weight, &d.terminal);
  const Eigen::VectorXd reward = gather(d.reward, g.order);
  const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> terminal = gather(d.terminal, g.order);
  const Eigen::VectorXi next_action = d.next_action.size() > 0 ? gather(d.next_action, g.order) : Eigen::VectorXi();

  // Per fit (fold, action) the weight mass and the weighted sum of a row vector, per centre; each
  // fit's rows summed in order, so the result does not depend on the scheduling.
  auto weighted_sums = [&](const Eigen::VectorXd& y, Eigen::MatrixXd& out) {
    out.setZero(f, fits);
    tbb::parallel_for(0, fits, [&](int k) {
      const int grp = g.train(k / a_count, k % a_count);
      for (Eigen::Index r = g.first(grp); r < g.first(grp) + g.count(grp); ++r) {
        const double yr = y.size() > 0 ? y(r) : 1.0;
        for (Eigen::Index e = phi.start[static_cast<std::size_t>(r)]; e < phi.start[static_cast<std::size_t>(r) + 1]; ++e) {
          out(phi.col[static_cast<std::size_t>(e)], k) += phi.val[static_cast<std::size_t>(e)] * yr;
        }
      }
    });
  };
  Eigen::MatrixXd mass;
  weighted_sums(Eigen::VectorXd(), mass);

  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  // w: the folds' fits side by side (F × folds·A).
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(f, fits);
  if (d.start_theta.size() > 0) {
    w = (d.start_theta.array().colwise() * is_weight.array()).matrix().replicate(1, folds);
  } else if (o.goal_radial_init && d.initial_value.size() == n) {
    // The weighted mean of the initial value at every centre (over all training rows).
    Eigen::MatrixXd rhs;
    weighted_sums(gather(d.initial_value, g.order), rhs);
    const Eigen::VectorXd t = mass.rowwise().sum(), s = rhs.rowwise().sum();
    w.colwise() = (t.array() > 0.0).select(s.array() / t.array(), 0.0).matrix();
  }
  auto mean_fit = [&](const Eigen::MatrixXd& fitted) {
    Eigen::MatrixXd m = fitted.leftCols(a_count);
    for (int k = 1; k < folds; ++k) m += fitted.middleCols(k * a_count, a_count);
    return Eigen::MatrixXd(m / folds);
  };
  // The bootstrapped value of every row (bootstrapped_value; 0 for terminal rows).
  auto bootstrap = [&](const Eigen::MatrixXd& fit, Eigen::VectorXd& value) {
    const RowMajor wr = fit;
    value.resize(n);
    tbb::parallel_for(Eigen::Index{0}, (n + kBlock - 1) / kBlock, [&](Eigen::Index b) {
      Eigen::RowVectorXd q(fits);
      const Eigen::Index r0 = b * kBlock, len = std::min(kBlock, n - r0);
      for (Eigen::Index r = r0; r < r0 + len; ++r) {
        if (terminal(r)) {
          value(r) = 0.0;
          continue;
        }
        next.row_times(r, wr, q);
        value(r) = bootstrapped_value(q, r, g, next_action, d.value_min, d.value_max);
      }
    });
  };

  FqiResult result;
  result.initial_theta = mean_fit(w);
  Eigen::MatrixXd theta = result.initial_theta;
  result.setup_seconds = seconds_since(t0);
  const Eigen::Index live_rows = n - static_cast<Eigen::Index>(d.terminal.cast<Eigen::Index>().sum());
  const Eigen::Index hold_rows = n - train_rows;
  Eigen::VectorXd boot, next_boot, y(n);
  bootstrap(w, boot);
  Eigen::MatrixXd next_w(f, fits), rhs;
  std::vector<double> train_sq(static_cast<std::size_t>(fits)), hold_sq(static_cast<std::size_t>(a_count));
  std::vector<Eigen::MatrixXd> tail;  // the last average_last iterates of θ
  for (int it = 1; it <= o.max_iterations; ++it) {
    const auto ti = std::chrono::steady_clock::now();
    y = reward + d.gamma * boot;
    weighted_sums(y, rhs);
    for (int k = 0; k < folds; ++k) {
      // Weighted means per centre, shrunk toward the mean over all actions (an average too).
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(f), total = Eigen::VectorXd::Zero(f);
      for (int a = 0; a < a_count; ++a) {
        sum += rhs.col(k * a_count + a);
        total += mass.col(k * a_count + a);
      }
      const Eigen::VectorXd pool = (total.array() > 0.0).select(sum.array() / total.array(), 0.0).matrix();
      tbb::parallel_for(0, a_count, [&](int a) {
        const int j = k * a_count + a, grp = g.train(k, a);
        const Eigen::Index r0 = g.first(grp), len = g.count(grp);
        const double m = o.ridge * static_cast<double>(len) / weights;
        const Eigen::ArrayXd num = rhs.col(j).array() + m * pool.array(), den = mass.col(j).array() + m;
        next_w.col(j) = (den > 0.0).select(num / den, pool.array()).matrix().cwiseProduct(is_weight);
        double sq = 0.0;
        for (Eigen::Index r = r0; r < r0 + len; ++r) {
          const double e = phi.row_dot(r, next_w.col(j)) - y(r);
          sq += e * e;
        }
        train_sq[static_cast<std::size_t>(j)] = sq;
      });
    }
    const Eigen::MatrixXd fitted_mean = mean_fit(next_w);
    tbb::parallel_for(0, a_count, [&](int a) {
      const Eigen::Index h0 = g.first(g.held(a)), hlen = g.count(g.held(a));
      double sq = 0.0;
      for (Eigen::Index r = h0; r < h0 + hlen; ++r) {
        const double e = phi.row_dot(r, fitted_mean.col(a)) - y(r);
        sq += e * e;
      }
      hold_sq[static_cast<std::size_t>(a)] = sq;
    });
    bootstrap(next_w, next_boot);
    FqiIteration stats;
    stats.iteration = it;
    stats.max_delta = (fitted_mean - theta).colwise().norm().maxCoeff();
    stats.value_delta = std::sqrt((next_boot - boot).squaredNorm() / static_cast<double>(std::max<Eigen::Index>(live_rows, 1)));
    w.swap(next_w);
    boot.swap(next_boot);
    theta = fitted_mean;
    stats.seconds = seconds_since(ti);
    if (end_iteration(result, stats, train_sq, hold_sq, train_rows, hold_rows, theta, tail, o, callback)) break;
  }
  end_iterations(result, theta, tail, o);
  return result;
}

}  // namespace hopnav::rl::detail
