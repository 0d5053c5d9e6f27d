#include "hopnav/rl/localization.hpp"

#include <cmath>
#include <limits>

#include "hopnav/core/error.hpp"

namespace hopnav::rl {

dynamics::RestPoint noisy_fix(const dynamics::HopSimulator& sim, const dynamics::RestPoint& rest, double sigma_m, core::Rng& rng) {
  if (!(sigma_m >= 0.0) || !std::isfinite(sigma_m)) throw InputError("localization", "sigma must be finite and not negative");
  if (sigma_m == 0.0) return rest;
  const dynamics::LaunchFrame f = sim.launch_frame(rest);
  const double g1 = rng.normal(), g2 = rng.normal();
  return sim.rest_point_near(rest.surface + sigma_m * (g1 * f.e1 + g2 * f.e2));
}

double update_belief(Belief& belief, const Eigen::Vector3d& fix, double sigma_m) {
  if (!(sigma_m > 0.0)) throw InputError("localization", "the fix's sigma must be positive");
  const auto n = static_cast<Eigen::Index>(belief.particles.size());
  if (belief.weights.size() != n) throw InternalError("belief: particles and weights differ in number");
  // In logs, shifted by the largest: a fix far from every particle must not underflow to 0/0.
  Eigen::VectorXd log_w(n);
  double top = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double w = belief.weights(k);
    log_w(k) = w > 0.0 ? std::log(w) - (belief.particles[static_cast<std::size_t>(k)].surface - fix).squaredNorm() / (2.0 * sigma_m * sigma_m)
                       : -std::numeric_limits<double>::infinity();
    top = std::max(top, log_w(k));
  }
  if (!std::isfinite(top)) return top;
  double total = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) total += (belief.weights(k) = std::exp(log_w(k) - top));
  belief.weights /= total;
  return top + std::log(total);  // log Σ w_k exp(−d_k²/2σ²), before normalizing
}

bool resample_belief(Belief& belief, core::Rng& rng) {
  const auto n = static_cast<Eigen::Index>(belief.particles.size());
  if (n == 0) return false;
  const double ess = 1.0 / belief.weights.squaredNorm();
  if (ess >= 0.5 * static_cast<double>(n)) return false;
  std::vector<dynamics::RestPoint> out;
  out.reserve(belief.particles.size());
  const double step = 1.0 / static_cast<double>(n);
  double u = rng.uniform() * step, cumulative = belief.weights(0);
  Eigen::Index k = 0;
  for (Eigen::Index j = 0; j < n; ++j, u += step) {
    while (u > cumulative && k + 1 < n) cumulative += belief.weights(++k);
    out.push_back(belief.particles[static_cast<std::size_t>(k)]);
  }
  belief.particles = std::move(out);
  belief.weights = Eigen::VectorXd::Constant(n, step);
  return true;
}

QmdpPolicy::QmdpPolicy(std::shared_ptr<const surface_features::FeatureMap> features, Eigen::MatrixXd theta, const ActionGrid& grid)
    : q_(std::move(features), std::move(theta), grid) {}

HopCommand QmdpPolicy::act(const dynamics::RestPoint& rest, core::Rng& rng) const { return q_.act(rest, rng); }

HopCommand QmdpPolicy::act_on_belief(const Belief& belief, const dynamics::RestPoint& fix, core::Rng& rng) const {
  if (belief.particles.empty()) return act(fix, rng);
  Points3 s(static_cast<Eigen::Index>(belief.particles.size()), 3);
  for (std::size_t k = 0; k < belief.particles.size(); ++k) s.row(static_cast<Eigen::Index>(k)) = belief.particles[k].surface.transpose();
  const Eigen::RowVectorXd q = belief.weights.transpose() * q_.q_values(s);
  Eigen::Index a = 0;
  q.maxCoeff(&a);
  return grid_command(q_.grid(), static_cast<int>(a));
}

}  // namespace hopnav::rl
