#pragma once
// What fqi.cpp and kernel_averager.cpp share (private to rl): the checks of FqiData and the
// grouping of rows by fold and action.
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

/// The kernel averager (FqiOptions::Method::averager) on sparse weights; `d` already validated.
FqiResult kernel_averager_iteration(const FqiData& d, const FqiOptions& o, const FqiCallback& callback);

}  // namespace hopnav::rl::detail
