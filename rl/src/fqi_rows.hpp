#pragma once
// What fqi.cpp and kernel_averager.cpp share (private to rl): the checks of FqiData and the
// grouping of rows by fold and action.
#include <algorithm>
#include <chrono>
#include <vector>

#include "hopnav/rl/fqi.hpp"

namespace hopnav::rl::detail {

/// Throws InputError ("fqi") for inconsistent sizes, out-of-range actions, non-finite data or bad options.
void validate_fqi(const FqiData& d, const FqiOptions& o);

/// Rows grouped by (fold, action), then the held-out rows by action: training rows of fold k and
/// action a are group k·A + a, held-out rows of action a group folds·A + a. `order` lists the
/// rows of the data in that grouped order (stable: rows of a group keep their order).
struct Groups {
  int folds = 1, actions = 1;
  std::vector<Eigen::Index> begin, order;
  [[nodiscard]] Eigen::Index first(int g) const { return begin[static_cast<std::size_t>(g)]; }
  [[nodiscard]] Eigen::Index count(int g) const { return begin[static_cast<std::size_t>(g) + 1] - begin[static_cast<std::size_t>(g)]; }
  [[nodiscard]] int train(int fold, int a) const { return fold * actions + a; }
  [[nodiscard]] int held(int a) const { return folds * actions + a; }
  [[nodiscard]] Eigen::Index train_rows() const { return first(held(0)); }
};
Groups group_order(const FqiData& d, const FqiOptions& o);

constexpr Eigen::Index kBlock = 4096;  // rows per task of the target computation

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The bootstrapped value of non-terminal row r (grouped order) from q, its Q(s′, ·) under every
/// fit side by side (folds·A): a training row of fold k takes a* from fold k's fit and its value
/// from the other fold's (the same fold's without cross-fitting); held-out rows act greedily on
/// the mean fit; with next_action (FQE) the fixed action, valued by the folds' mean. Clamped to
/// [value_min, value_max].
template <class Q>
double bootstrapped_value(const Q& q, Eigen::Index r, const Groups& g, const Eigen::VectorXi& next_action, double value_min, double value_max) {
  const int a_count = g.actions, folds = g.folds;
  const Eigen::Index train_rows = g.train_rows(), fold1 = folds == 2 ? g.first(g.train(1, 0)) : train_rows;
  double v = 0.0;
  if (next_action.size() > 0) {
    for (int k = 0; k < folds; ++k) v += q(k * a_count + next_action(r));
    v /= folds;
  } else if (r < train_rows) {
    const int k = r < fold1 ? 0 : 1, other = folds == 2 ? 1 - k : k;
    Eigen::Index a = 0;
    q.segment(k * a_count, a_count).maxCoeff(&a);
    v = q(other * a_count + a);
  } else {
    Eigen::RowVectorXd mean = q.segment(0, a_count);
    for (int k = 1; k < folds; ++k) mean += q.segment(k * a_count, a_count);
    v = mean.maxCoeff() / folds;
  }
  return std::clamp(v, value_min, value_max);
}

/// The end of an iteration, alike for both learners: its residuals from the per-fit squared sums
/// (summed in a fixed order, so the figures do not depend on the scheduling), the record, the
/// divergence check, the tail of iterates, the callback and the convergence test. Returns
/// whether to stop.
bool end_iteration(FqiResult& result, FqiIteration stats, const std::vector<double>& train_sq, const std::vector<double>& hold_sq,
                   Eigen::Index train_rows, Eigen::Index hold_rows, const Eigen::MatrixXd& theta, std::vector<Eigen::MatrixXd>& tail,
                   const FqiOptions& o, const FqiCallback& callback);

/// θ of the result: the last iterate, or the tail average when the cap was reached unconverged.
void end_iterations(FqiResult& result, const Eigen::MatrixXd& theta, const std::vector<Eigen::MatrixXd>& tail, const FqiOptions& o);

/// The kernel averager (FqiOptions::Method::averager) on sparse weights; `d` already validated.
FqiResult kernel_averager_iteration(const FqiData& d, const FqiOptions& o, const FqiCallback& callback);

}  // namespace hopnav::rl::detail
