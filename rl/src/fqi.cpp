// Fitted Q-iteration. Written on Eigen + TBB: the algorithm is a few dense products and
// per-action least-squares solves, which no library offers as such.
#include "hopnav/rl/fqi.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <tbb/parallel_for.h>

#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"
#include "fqi_rows.hpp"

namespace hopnav::rl {
namespace {

using detail::Groups;
using detail::kBlock;
using detail::seconds_since;

template <class M>
M gather_rows(const M& m, const std::vector<Eigen::Index>& order) {
  M out(static_cast<Eigen::Index>(order.size()), m.cols());
  tbb::parallel_for(Eigen::Index{0}, static_cast<Eigen::Index>(order.size()),
                    [&](Eigen::Index i) { out.row(i) = m.row(order[static_cast<std::size_t>(i)]); });
  return out;
}

/// The data's rows in the grouped order (detail::Groups), as a new FqiData.
FqiData grouped(const FqiData& in, const Groups& g) {
  FqiData d;
  d.phi = gather_rows(in.phi, g.order);
  d.phi_next = gather_rows(in.phi_next, g.order);
  d.action = gather_rows(in.action, g.order);
  d.reward = gather_rows(in.reward, g.order);
  d.terminal = gather_rows(in.terminal, g.order);
  if (in.initial_value.size() > 0) d.initial_value = gather_rows(in.initial_value, g.order);
  if (in.next_action.size() > 0) d.next_action = gather_rows(in.next_action, g.order);
  d.start_theta = in.start_theta;
  d.scale_group = in.scale_group;
  d.actions = in.actions;
  d.gamma = in.gamma;
  d.value_min = in.value_min;
  d.value_max = in.value_max;
  return d;
}

/// The affine change of feature coordinates the fit works in: φ̃_j = (φ_j − mean_j) / scale_j for
/// the non-constant columns, the intercept column (the first non-zero constant) unchanged and
/// unpenalized. `penalty` is P's diagonal.
struct Scaling {
  Eigen::VectorXd mean, scale, penalty;
  Eigen::Index intercept = -1;
  double intercept_value = 1.0;

  /// θ in the caller's units from the fit's parameters w (F × A).
  [[nodiscard]] Eigen::MatrixXd to_caller(const Eigen::MatrixXd& w) const {
    Eigen::MatrixXd theta = w.array().colwise() / scale.array();
    if (intercept >= 0) theta.row(intercept) -= (mean.array() / scale.array()).matrix().transpose() * w / intercept_value;
    return theta;
  }
  /// The fit's parameters from θ in the caller's units (to_caller's inverse).
  [[nodiscard]] Eigen::MatrixXd from_caller(const Eigen::MatrixXd& theta) const {
    Eigen::MatrixXd w = theta.array().colwise() * scale.array();
    if (intercept >= 0) w.row(intercept) += mean.transpose() * theta / intercept_value;
    return w;
  }
};

/// Fits the scaling on the training rows and applies it to phi and phi_next in place.
Scaling standardize(FqiData& d, Eigen::Index train_rows, bool on) {
  const Eigen::Index f = d.phi.cols();
  Scaling s;
  s.mean = Eigen::VectorXd::Zero(f);
  s.scale = Eigen::VectorXd::Ones(f);
  s.penalty = Eigen::VectorXd::Ones(f);
  if (!on) return s;
  const auto rows = d.phi.topRows(train_rows);
  const Eigen::VectorXd mean = rows.colwise().mean().transpose();
  std::vector<bool> constant(static_cast<std::size_t>(f));
  for (Eigen::Index j = 0; j < f; ++j) {
    const double sd = std::sqrt((rows.col(j).array() - mean(j)).square().mean());
    constant[static_cast<std::size_t>(j)] = !(sd > 1e-12 * std::max(1.0, std::abs(mean(j))));
    if (constant[static_cast<std::size_t>(j)]) {
      if (s.intercept < 0 && mean(j) != 0.0) {
        s.intercept = j;
        s.intercept_value = mean(j);
        s.penalty(j) = 0.0;
      }
    } else {
      s.scale(j) = sd;
    }
  }
  if (d.scale_group.size() == f) {
    // One scale per group: the root mean of its non-constant columns' variances.
    std::map<int, std::pair<double, int>> sum;
    for (Eigen::Index j = 0; j < f; ++j) {
      if (d.scale_group(j) >= 0 && !constant[static_cast<std::size_t>(j)]) {
        auto& [ss, count] = sum[d.scale_group(j)];
        ss += s.scale(j) * s.scale(j);
        ++count;
      }
    }
    for (Eigen::Index j = 0; j < f; ++j) {
      if (d.scale_group(j) >= 0 && !constant[static_cast<std::size_t>(j)]) {
        const auto& [ss, count] = sum[d.scale_group(j)];
        s.scale(j) = std::sqrt(ss / count);
      }
    }
  }
  for (Eigen::Index j = 0; j < f; ++j) {
    // Centring needs an intercept to absorb the shift; without one, columns are only scaled.
    if (!constant[static_cast<std::size_t>(j)] && s.intercept >= 0) s.mean(j) = mean(j);
  }
  auto apply = [&](Eigen::MatrixXd& m) {
    tbb::parallel_for(Eigen::Index{0}, f, [&](Eigen::Index j) {
      if (s.scale(j) != 1.0 || s.mean(j) != 0.0) m.col(j) = (m.col(j).array() - s.mean(j)) / s.scale(j);
    });
  };
  apply(d.phi);
  apply(d.phi_next);
  return s;
}

Eigen::MatrixXd gram_of(const Eigen::Ref<const Eigen::MatrixXd>& rows) {
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(rows.cols(), rows.cols());
  G.selfadjointView<Eigen::Lower>().rankUpdate(rows.transpose());
  G.triangularView<Eigen::StrictlyUpper>() = G.transpose();
  return G;
}

/// The bootstrapped value of every row (detail::bootstrapped_value; 0 for terminal rows). w holds
/// the folds' fits side by side (F × folds·A). A cross-fitted training row needs all A values of
/// its own fold's fit (for a*) but one of the other's: the block product takes only the own
/// fold's columns and the other value is one dot product. The product is the iteration's cost
/// (N·F·folds·A multiply-adds), so this halves it (since 0.17; bench_fqi).
void bootstrap(const FqiData& d, const Groups& g, const Eigen::MatrixXd& w, Eigen::VectorXd& value) {
  const Eigen::Index n = d.phi_next.rows();
  const int a_count = g.actions;
  const bool split = g.folds == 2 && d.next_action.size() == 0;
  // The row ranges alike in what they need: each training fold's rows, then the held-out rows.
  const Eigen::Index train_rows = g.train_rows(), fold1 = split ? g.first(g.train(1, 0)) : train_rows;
  const std::array<Eigen::Index, 4> edge{0, fold1, train_rows, n};
  std::vector<std::pair<Eigen::Index, int>> blocks;  // (first row, range)
  for (int s = 0; s < 3; ++s) {
    for (Eigen::Index r0 = edge[s]; r0 < edge[s + 1]; r0 += kBlock) blocks.emplace_back(r0, s);
  }
  tbb::parallel_for(std::size_t{0}, blocks.size(), [&](std::size_t b) {
    const auto [r0, s] = blocks[b];
    const Eigen::Index len = std::min(kBlock, edge[s + 1] - r0);
    if (split && s < 2) {
      const int own = s, other = 1 - s;
      const Eigen::MatrixXd q = d.phi_next.middleRows(r0, len) * w.middleCols(own * a_count, a_count);
      for (Eigen::Index i = 0; i < len; ++i) {
        const Eigen::Index r = r0 + i;
        if (d.terminal(r)) {
          value(r) = 0.0;
          continue;
        }
        Eigen::Index a = 0;
        q.row(i).maxCoeff(&a);
        value(r) = std::clamp(d.phi_next.row(r).dot(w.col(other * a_count + a)), d.value_min, d.value_max);
      }
      return;
    }
    const Eigen::MatrixXd q = d.phi_next.middleRows(r0, len) * w;
    for (Eigen::Index i = 0; i < len; ++i) {
      const Eigen::Index r = r0 + i;
      value(r) = d.terminal(r) ? 0.0 : detail::bootstrapped_value(q.row(i), r, g, d.next_action, d.value_min, d.value_max);
    }
  });
}

}  // namespace

const char* learner_name(const FqiOptions& o) {
  if (o.method == FqiOptions::Method::lspi) return "lspi";
  if (o.method == FqiOptions::Method::averager) return "kernel";
  return !o.standardize && !o.pooled_shrinkage && !o.cross_fit ? "plain" : "robust";
}

bool held_out(const FqiOptions& options, std::int64_t row) {
  const std::uint64_t h = core::mix64(options.holdout_seed ^ core::mix64(static_cast<std::uint64_t>(row)));
  return static_cast<double>(h >> 11) * 0x1.0p-53 < options.holdout_fraction;
}

FqiResult least_squares_policy_iteration(const FqiData& data, const FqiOptions& options, const FqiCallback& callback) {
  FqiOptions o = options;
  o.cross_fit = false;  // one fit: the folds are FQI's
  detail::validate_fqi(data, o);
  if (data.next_action.size() > 0) throw InputError("fqi", "LSPI learns a policy: next actions are not an input");
  if (data.start_theta.size() > 0) throw InputError("fqi", "LSPI starts from a policy: a start θ is not an input");
  const auto t0 = std::chrono::steady_clock::now();
  const Groups g = detail::group_order(data, o);
  FqiData d = grouped(data, g);
  const Eigen::Index f = d.phi.cols(), train_rows = g.train_rows();
  const int a_count = d.actions;
  if (train_rows == 0) throw InputError("fqi", "every sample is held out");
  const Scaling sc = standardize(d, train_rows, o.standardize);
  const Eigen::Index dim = f * a_count;
  // The parts that do not change with the policy: each action's Gram block (with its ridge) and b.
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(dim);
  tbb::parallel_for(0, a_count, [&](int a) {
    const Eigen::Index r0 = g.first(g.train(0, a)), len = g.count(g.train(0, a));
    Eigen::MatrixXd G = gram_of(d.phi.middleRows(r0, len));
    G.diagonal() += o.ridge * static_cast<double>(std::max<Eigen::Index>(len, 1)) * sc.penalty;
    D.block(a * f, a * f, f, f) = G;
    b.segment(a * f, f) = d.phi.middleRows(r0, len).transpose() * d.reward.segment(r0, len);
  });
  // The starting policy: greedy in the least-squares fit of the initial value (all actions alike:
  // action 0) — or action 0 everywhere.
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(f, a_count);
  Eigen::VectorXi next(train_rows);
  next.setZero();
  FqiResult result;
  result.initial_theta = sc.to_caller(w);
  result.setup_seconds = seconds_since(t0);
  Eigen::MatrixXd theta = result.initial_theta;
  Eigen::VectorXd v_old = Eigen::VectorXd::Zero(train_rows);
  for (int it = 1; it <= o.max_iterations; ++it) {
    const auto ti = std::chrono::steady_clock::now();
    // A = D − γ C, C's block (a, a′) = Σ over rows of action a whose next greedy action is a′.
    Eigen::MatrixXd A = D;
    std::vector<Eigen::MatrixXd> rows_c(static_cast<std::size_t>(a_count));
    tbb::parallel_for(0, a_count, [&](int a) {
      const Eigen::Index r0 = g.first(g.train(0, a)), len = g.count(g.train(0, a));
      Eigen::MatrixXd C = Eigen::MatrixXd::Zero(f, dim);  // block row a of C
      for (Eigen::Index i = r0; i < r0 + len; ++i) {
        if (d.terminal(i)) continue;
        C.middleCols(next(i) * f, f).noalias() += d.phi.row(i).transpose() * d.phi_next.row(i);
      }
      rows_c[static_cast<std::size_t>(a)] = std::move(C);
    });
    for (int a = 0; a < a_count; ++a) A.middleRows(a * f, f) -= d.gamma * rows_c[static_cast<std::size_t>(a)];
    const Eigen::VectorXd solution = A.partialPivLu().solve(b);
    const Eigen::MatrixXd next_w = Eigen::Map<const Eigen::MatrixXd>(solution.data(), f, a_count);
    if (!next_w.allFinite()) throw InternalError("fqi: LSPI produced non-finite parameters (a singular system: raise the ridge)");
    // The new policy at the sampled next states, its value there, and the Bellman residual.
    Eigen::VectorXi new_next(train_rows);
    Eigen::VectorXd v_new(train_rows);
    tbb::parallel_for(Eigen::Index{0}, (train_rows + kBlock - 1) / kBlock, [&](Eigen::Index blk) {
      const Eigen::Index r0 = blk * kBlock, len = std::min(kBlock, train_rows - r0);
      const Eigen::MatrixXd q = d.phi_next.middleRows(r0, len) * next_w;
      for (Eigen::Index i = 0; i < len; ++i) {
        const double best = q.row(i).maxCoeff();
        // Ties (within rounding) go to the lowest action, so equal actions do not flip forever.
        Eigen::Index a = 0;
        while (q(i, a) < best - 1e-12 * (1.0 + std::abs(best))) ++a;
        v_new(r0 + i) = d.terminal(r0 + i) ? 0.0 : best;
        new_next(r0 + i) = static_cast<int>(a);
      }
    });
    Eigen::Index changed = 0, live = 0;
    double sq = 0.0;
    for (Eigen::Index i = 0; i < train_rows; ++i) {
      if (d.terminal(i)) continue;
      ++live;
      changed += new_next(i) != next(i) ? 1 : 0;
    }
    for (int a = 0; a < a_count; ++a) {
      const Eigen::Index r0 = g.first(g.train(0, a)), len = g.count(g.train(0, a));
      const Eigen::VectorXd y = d.reward.segment(r0, len) + d.gamma * v_new.segment(r0, len);
      sq += (d.phi.middleRows(r0, len) * next_w.col(a) - y).squaredNorm();
    }
    FqiIteration stats;
    stats.iteration = it;
    stats.max_delta = live > 0 ? static_cast<double>(changed) / static_cast<double>(live) : 0.0;
    stats.value_delta = std::sqrt((v_new - v_old).squaredNorm() / static_cast<double>(std::max<Eigen::Index>(live, 1)));
    stats.train_residual = std::sqrt(sq / static_cast<double>(train_rows));
    stats.holdout_residual = std::numeric_limits<double>::quiet_NaN();
    w = next_w;
    next = new_next;
    v_old = v_new;
    theta = sc.to_caller(w);
    stats.seconds = seconds_since(ti);
    result.history.push_back(stats);
    const bool go_on = !callback || callback(stats, theta);
    if (stats.max_delta < o.tolerance) {
      result.converged = true;
      break;
    }
    if (!go_on) break;
  }
  result.theta = theta;
  return result;
}

Eigen::MatrixXd fit_time_to_end(FqiData d, const Eigen::VectorXd& hop_time_s, const Eigen::MatrixXd& theta, double t_max_s, double horizon_s,
                                FqiOptions o) {
  if (hop_time_s.size() != d.phi.rows()) throw InputError("fqi", "hop times differ in length from the transitions");
  if (!(t_max_s > 0.0) || !(horizon_s > 0.0)) throw InputError("fqi", "t_max and the horizon must be positive");
  if (!hop_time_s.allFinite() || hop_time_s.minCoeff() < 0.0) throw InputError("fqi", "hop times must be finite and not negative");
  Eigen::VectorXd unused;
  greedy(d.phi_next, theta, unused, d.next_action);
  // In units of t_max, so the tolerance reads as for the value (a fraction of t_max).
  d.reward = hop_time_s / t_max_s;
  d.gamma = 1.0;
  d.value_min = 0.0;
  d.value_max = horizon_s / t_max_s;
  d.initial_value.resize(0);
  d.start_theta.resize(0, 0);
  o.cross_fit = false;
  o.goal_radial_init = false;
  return fitted_q_iteration(std::move(d), o).theta * t_max_s;
}

Eigen::MatrixXd fit_hazard_to_end(FqiData d, const Eigen::VectorXd& hazard, const Eigen::MatrixXd& theta, FqiOptions o) {
  if (hazard.size() != d.phi.rows()) throw InputError("fqi", "hazard labels differ in length from the transitions");
  if (!hazard.allFinite() || hazard.minCoeff() < 0.0 || hazard.maxCoeff() > 1.0) throw InputError("fqi", "hazard labels must lie in [0, 1]");
  Eigen::VectorXd unused;
  greedy(d.phi_next, theta, unused, d.next_action);
  d.reward = hazard;
  d.gamma = 1.0;
  d.value_min = 0.0;
  d.value_max = 1.0;
  d.initial_value.resize(0);
  d.start_theta.resize(0, 0);
  o.cross_fit = false;
  o.goal_radial_init = false;
  return fitted_q_iteration(std::move(d), o).theta;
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

FqiResult fitted_q_iteration(const FqiData& data, const FqiOptions& o, const FqiCallback& callback) {
  detail::validate_fqi(data, o);
  if (o.method == FqiOptions::Method::averager) return detail::kernel_averager_iteration(data, o, callback);
  const auto t0 = std::chrono::steady_clock::now();
  const Groups g = detail::group_order(data, o);
  FqiData d = grouped(data, g);
  const Eigen::Index n = d.phi.rows(), f = d.phi.cols();
  const int a_count = d.actions, folds = g.folds;
  const Eigen::Index train_rows = g.train_rows();
  if (train_rows == 0) throw InputError("fqi", "every sample is held out");
  const Scaling sc = standardize(d, train_rows, o.standardize);
  const Eigen::VectorXd P = sc.penalty;

  // Per fold and action the penalized Gram matrix, factored once (LDLT: robust to a semidefinite
  // Gram when ridge = 0); per fold the pooled one.
  const int fits = folds * a_count;
  std::vector<Eigen::MatrixXd> gram(static_cast<std::size_t>(fits));
  std::vector<Eigen::LDLT<Eigen::MatrixXd>> factor(static_cast<std::size_t>(fits)), pooled(static_cast<std::size_t>(folds));
  tbb::parallel_for(0, fits, [&](int k) {
    const int grp = g.train(k / a_count, k % a_count);
    Eigen::MatrixXd& G = gram[static_cast<std::size_t>(k)];
    G = gram_of(d.phi.middleRows(g.first(grp), g.count(grp)));
    Eigen::MatrixXd R = G;
    R.diagonal() += o.ridge * static_cast<double>(std::max<Eigen::Index>(g.count(grp), 1)) * P;
    factor[static_cast<std::size_t>(k)].compute(R);
  });
  Eigen::MatrixXd all = Eigen::MatrixXd::Zero(f, f);
  for (int k = 0; k < folds; ++k) {
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(f, f);
    Eigen::Index rows = 0;
    for (int a = 0; a < a_count; ++a) {
      G += gram[static_cast<std::size_t>(k * a_count + a)];
      rows += g.count(g.train(k, a));
    }
    all += G;
    G.diagonal() += o.pooled_ridge * static_cast<double>(std::max<Eigen::Index>(rows, 1)) * P;
    pooled[static_cast<std::size_t>(k)].compute(G);
  }
  gram.clear();

  // w: the folds' fits side by side (F × folds·A), in the fit's coordinates.
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(f, fits);
  if (d.start_theta.size() > 0) {
    w = sc.from_caller(d.start_theta).replicate(1, folds);
  } else if (o.goal_radial_init && d.initial_value.size() == n) {
    // Least-squares fit of the initial value over every training row.
    all.diagonal() += o.ridge * static_cast<double>(train_rows) * P;
    const Eigen::VectorXd rhs = d.phi.topRows(train_rows).transpose() * d.initial_value.head(train_rows);
    const Eigen::VectorXd w0 = all.ldlt().solve(rhs);
    w.colwise() = w0;
  }
  auto mean_fit = [&](const Eigen::MatrixXd& fitted) {
    Eigen::MatrixXd m = fitted.leftCols(a_count);
    for (int k = 1; k < folds; ++k) m += fitted.middleCols(k * a_count, a_count);
    return Eigen::MatrixXd(m / folds);
  };
  FqiResult result;
  result.initial_theta = sc.to_caller(mean_fit(w));
  Eigen::MatrixXd theta = result.initial_theta;
  result.setup_seconds = seconds_since(t0);

  const Eigen::Index live_rows = n - static_cast<Eigen::Index>(d.terminal.cast<Eigen::Index>().sum());
  Eigen::VectorXd boot(n), next_boot(n), y(n);
  bootstrap(d, g, w, boot);
  Eigen::MatrixXd next_w(f, fits), rhs(f, fits);
  std::vector<double> train_sq(static_cast<std::size_t>(fits)), hold_sq(static_cast<std::size_t>(a_count));
  std::vector<Eigen::MatrixXd> tail;  // the last average_last iterates of θ
  const Eigen::Index hold_rows = n - train_rows;
  for (int it = 1; it <= o.max_iterations; ++it) {
    const auto ti = std::chrono::steady_clock::now();
    y = d.reward + d.gamma * boot;
    tbb::parallel_for(0, fits, [&](int k) {
      const int grp = g.train(k / a_count, k % a_count);
      const Eigen::Index r0 = g.first(grp), len = g.count(grp);
      rhs.col(k) = d.phi.middleRows(r0, len).transpose() * y.segment(r0, len);
    });
    for (int k = 0; k < folds; ++k) {
      Eigen::VectorXd pool = Eigen::VectorXd::Zero(f);
      if (o.pooled_shrinkage && o.ridge > 0.0) {
        Eigen::VectorXd sum = Eigen::VectorXd::Zero(f);
        for (int a = 0; a < a_count; ++a) sum += rhs.col(k * a_count + a);  // in action order: deterministic
        pool = pooled[static_cast<std::size_t>(k)].solve(sum);
      }
      tbb::parallel_for(0, a_count, [&](int a) {
        const int j = k * a_count + a, grp = g.train(k, a);
        const Eigen::Index r0 = g.first(grp), len = g.count(grp);
        const double weight = o.ridge * static_cast<double>(std::max<Eigen::Index>(len, 1));
        next_w.col(j) = factor[static_cast<std::size_t>(j)].solve(rhs.col(j) + weight * P.cwiseProduct(pool));
        train_sq[static_cast<std::size_t>(j)] = (d.phi.middleRows(r0, len) * next_w.col(j) - y.segment(r0, len)).squaredNorm();
      });
    }
    const Eigen::MatrixXd fitted_mean = mean_fit(next_w);
    tbb::parallel_for(0, a_count, [&](int a) {
      const Eigen::Index h0 = g.first(g.held(a)), hlen = g.count(g.held(a));
      hold_sq[static_cast<std::size_t>(a)] = hlen > 0 ? (d.phi.middleRows(h0, hlen) * fitted_mean.col(a) - y.segment(h0, hlen)).squaredNorm() : 0.0;
    });
    bootstrap(d, g, next_w, next_boot);
    FqiIteration stats;
    stats.iteration = it;
    const Eigen::MatrixXd next_theta = sc.to_caller(fitted_mean);
    stats.max_delta = (next_theta - theta).colwise().norm().maxCoeff();
    // RMS, not max: with cross-fitting a row's bootstrapped value jumps where its fold's argmax
    // flips between actions the other fold values differently, so the max never settles.
    stats.value_delta = std::sqrt((next_boot - boot).squaredNorm() / static_cast<double>(std::max<Eigen::Index>(live_rows, 1)));
    w.swap(next_w);
    boot.swap(next_boot);
    theta = next_theta;
    stats.seconds = seconds_since(ti);
    if (detail::end_iteration(result, stats, train_sq, hold_sq, train_rows, hold_rows, theta, tail, o, callback)) break;
  }
  detail::end_iterations(result, theta, tail, o);
  return result;
}

namespace detail {

bool end_iteration(FqiResult& result, FqiIteration stats, const std::vector<double>& train_sq, const std::vector<double>& hold_sq,
                   Eigen::Index train_rows, Eigen::Index hold_rows, const Eigen::MatrixXd& theta, std::vector<Eigen::MatrixXd>& tail,
                   const FqiOptions& o, const FqiCallback& callback) {
  double train_total = 0.0, hold_total = 0.0;
  for (const double v : train_sq) train_total += v;
  for (const double v : hold_sq) hold_total += v;
  stats.train_residual = std::sqrt(train_total / static_cast<double>(train_rows));
  stats.holdout_residual = hold_rows > 0 ? std::sqrt(hold_total / static_cast<double>(hold_rows)) : std::numeric_limits<double>::quiet_NaN();
  result.history.push_back(stats);
  if (!std::isfinite(stats.max_delta)) throw InternalError("fqi: the iteration diverged (non-finite parameters)");
  tail.push_back(theta);
  if (static_cast<int>(tail.size()) > o.average_last) tail.erase(tail.begin());
  const bool go_on = !callback || callback(result.history.back(), theta);
  if (stats.value_delta < o.tolerance) {
    result.converged = true;
    return true;
  }
  return !go_on;
}

void end_iterations(FqiResult& result, const Eigen::MatrixXd& theta, const std::vector<Eigen::MatrixXd>& tail, const FqiOptions& o) {
  result.theta = theta;
  if (!result.converged && tail.size() > 1 && static_cast<int>(result.history.size()) == o.max_iterations) {
    result.theta = Eigen::MatrixXd::Zero(theta.rows(), theta.cols());
    for (const Eigen::MatrixXd& t : tail) result.theta += t;
    result.theta /= static_cast<double>(tail.size());
    result.averaged = true;
  }
}

void validate_fqi(const FqiData& d, const FqiOptions& o) {
  const Eigen::Index n = d.phi.rows();
  if (n == 0) throw InputError("fqi", "no transitions to learn from");
  if (d.phi_next.rows() != n || d.phi_next.cols() != d.phi.cols() || d.action.size() != n || d.reward.size() != n || d.terminal.size() != n ||
      (d.initial_value.size() != 0 && d.initial_value.size() != n)) {
    throw InputError("fqi", "features, actions, rewards and terminal flags differ in length");
  }
  if (d.scale_group.size() != 0 && d.scale_group.size() != d.phi.cols()) throw InputError("fqi", "scale groups differ in length from the features");
  if (d.start_theta.size() != 0 && (d.start_theta.rows() != d.phi.cols() || d.start_theta.cols() != d.actions || !d.start_theta.allFinite())) {
    throw InputError("fqi", "the start θ is not a finite features × actions matrix");
  }
  if (d.actions < 1 || d.action.minCoeff() < 0 || d.action.maxCoeff() >= d.actions) throw InputError("fqi", "action index out of range");
  const bool evaluation = d.next_action.size() > 0;
  if (evaluation && (d.next_action.size() != n || d.next_action.minCoeff() < 0 || d.next_action.maxCoeff() >= d.actions)) {
    throw InputError("fqi", "next actions differ in length or lie out of range");
  }
  if (!(d.gamma > 0.0 && (d.gamma < 1.0 || (evaluation && d.gamma == 1.0)))) {
    throw InputError("fqi", evaluation ? "gamma must lie in (0, 1]" : "gamma must lie in (0, 1)");
  }
  if (!(d.value_max > 0.0) || !std::isfinite(d.value_max)) throw InputError("fqi", "value_max must be positive");
  if (!(d.value_min <= 0.0) || !std::isfinite(d.value_min)) throw InputError("fqi", "value_min must be finite and not positive");
  if (!d.phi.allFinite() || !d.phi_next.allFinite() || !d.reward.allFinite() || !d.initial_value.allFinite()) {
    throw InputError("fqi", "non-finite features or rewards");
  }
  if (o.max_iterations < 1 || !(o.tolerance > 0.0) || !(o.ridge >= 0.0) || !(o.holdout_fraction >= 0.0 && o.holdout_fraction < 1.0) ||
      o.average_last < 1 || !(o.pooled_ridge >= 0.0)) {
    throw InputError("fqi", "bad options (iterations ≥ 1, tolerance > 0, ridges ≥ 0, holdout in [0, 1), average_last ≥ 1)");
  }
}

Groups group_order(const FqiData& d, const FqiOptions& o) {
  const Eigen::Index n = d.phi.rows();
  Groups g;
  g.actions = d.actions;
  g.folds = o.cross_fit ? 2 : 1;
  std::vector<int> key(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    // The fold hash is independent of the hold-out hash (another mix of the seed).
    const int fold = g.folds == 2 ? static_cast<int>(core::mix64(core::mix64(o.holdout_seed ^ 0xf01dULL) ^ static_cast<std::uint64_t>(i)) & 1U) : 0;
    key[static_cast<std::size_t>(i)] = held_out(o, i) ? g.held(d.action(i)) : g.train(fold, d.action(i));
  }
  g.order.resize(static_cast<std::size_t>(n));
  std::iota(g.order.begin(), g.order.end(), Eigen::Index{0});
  std::stable_sort(g.order.begin(), g.order.end(), [&](Eigen::Index x, Eigen::Index y) { return key[static_cast<std::size_t>(x)] < key[static_cast<std::size_t>(y)]; });
  g.begin.assign(static_cast<std::size_t>((g.folds + 1) * g.actions + 1), 0);
  for (const int k : key) ++g.begin[static_cast<std::size_t>(k) + 1];
  std::partial_sum(g.begin.begin(), g.begin.end(), g.begin.begin());
  return g;
}

}  // namespace detail

}  // namespace hopnav::rl
