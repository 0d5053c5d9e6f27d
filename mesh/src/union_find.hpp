#pragma once
// Union-find (disjoint sets) over 0..n-1, shared by the ICQ parser, validation and repair. By hand:
// CGAL's Union_find hands out handles, and these callers need plain indices with a fixed rule for
// the representative.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace hopnav::mesh::detail {

/// The smallest index of each class is its representative, so results never depend on the
/// order of joins. Path halving keeps finds near O(1).
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), std::int64_t{0}); }

  std::int64_t find(std::int64_t x) {
    while (parent_[static_cast<std::size_t>(x)] != x) {
      auto& p = parent_[static_cast<std::size_t>(x)];
      p = parent_[static_cast<std::size_t>(p)];
      x = p;
    }
    return x;
  }

  void join(std::int64_t a, std::int64_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }

 private:
  std::vector<std::int64_t> parent_;
};

}  // namespace hopnav::mesh::detail
