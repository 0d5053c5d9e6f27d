#include "hopnav/rl/time_correction.hpp"

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "hopnav/core/error.hpp"

namespace hopnav::rl {
namespace {

/// A cell of a uniform grid, packed into one key (21 bits per axis: ±10⁶ cells, far beyond a
/// body at the widths used; coordinates beyond are clamped, which only adds candidates).
std::int64_t cell_key(const Eigen::Vector3d& p, double cell) {
  std::int64_t key = 0;
  for (int d = 0; d < 3; ++d) {
    const double c = std::clamp(std::floor(p(d) / cell), -1048575.0, 1048575.0);
    key = (key << 21) | (static_cast<std::int64_t>(c) + 1048576);
  }
  return key;
}

Eigen::Vector3d cell_of(const Eigen::Vector3d& p, double cell) {
  return Eigen::Vector3d(std::floor(p(0) / cell), std::floor(p(1) / cell), std::floor(p(2) / cell));
}

}  // namespace

TimeCorrection fit_time_correction(const Points3& points, const Eigen::VectorXd& residual_s, double bandwidth_m, double shrinkage) {
  if (points.rows() != residual_s.size()) throw InputError("time correction", "points and residuals differ in number");
  if (!(bandwidth_m > 0.0) || !std::isfinite(bandwidth_m) || !(shrinkage >= 0.0)) {
    throw InputError("time correction", "needs a positive bandwidth and a non-negative shrinkage");
  }
  if (!points.allFinite() || !residual_s.allFinite()) throw InputError("time correction", "non-finite points or residuals");
  // Pool per cell of h/2: the kernel hardly varies across one, and the anchors stay few.
  const double cell = 0.5 * bandwidth_m;
  std::unordered_map<std::int64_t, Eigen::Index> slot;
  std::vector<Eigen::Vector3d> sum_p;
  std::vector<double> sum_r, n;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    const auto [it, added] = slot.try_emplace(cell_key(p, cell), static_cast<Eigen::Index>(sum_r.size()));
    if (added) {
      sum_p.emplace_back(Eigen::Vector3d::Zero());
      sum_r.push_back(0.0);
      n.push_back(0.0);
    }
    const auto k = static_cast<std::size_t>(it->second);
    sum_p[k] += p;
    sum_r[k] += residual_s(i);
    n[k] += 1.0;
  }
  TimeCorrection c;
  c.bandwidth_m = bandwidth_m;
  c.shrinkage = shrinkage;
  const auto k = static_cast<Eigen::Index>(sum_r.size());
  c.points.resize(k, 3);
  c.sum_s.resize(k);
  c.count.resize(k);
  for (Eigen::Index j = 0; j < k; ++j) {
    const auto s = static_cast<std::size_t>(j);
    c.points.row(j) = (sum_p[s] / n[s]).transpose();
    c.sum_s(j) = sum_r[s];
    c.count(j) = n[s];
  }
  return c;
}

Eigen::VectorXd time_correction_at(const TimeCorrection& correction, const Points3& x) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(x.rows());
  if (correction.empty()) return out;
  const double h = correction.bandwidth_m, cutoff = 3.0 * h;
  // Anchors by cells of the cutoff: a point's neighbours lie in its cell's 27.
  std::unordered_map<std::int64_t, std::vector<Eigen::Index>> grid;
  for (Eigen::Index j = 0; j < correction.points.rows(); ++j) grid[cell_key(correction.points.row(j).transpose(), cutoff)].push_back(j);
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const Eigen::Vector3d p = x.row(i).transpose(), c = cell_of(p, cutoff);
    double num = 0.0, den = correction.shrinkage;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(cell_key(((c + Eigen::Vector3d(dx, dy, dz)).array() + 0.5).matrix() * cutoff, cutoff));
          if (it == grid.end()) continue;
          for (const Eigen::Index j : it->second) {
            const double d2 = (correction.points.row(j).transpose() - p).squaredNorm();
            if (d2 > cutoff * cutoff) continue;
            const double w = std::exp(-0.5 * d2 / (h * h));
            num += w * correction.sum_s(j);
            den += w * correction.count(j);
          }
        }
      }
    }
    out(i) = den > 0.0 ? num / den : 0.0;
  }
  return out;
}

}  // namespace hopnav::rl
