#include "hopnav/rl/localization.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"

namespace hopnav::rl {

dynamics::RestPoint noisy_fix(const dynamics::HopSimulator& sim, const dynamics::RestPoint& rest, double sigma_m, core::Rng& rng) {
  if (!(sigma_m >= 0.0) || !std::isfinite(sigma_m)) throw InputError("localization", "sigma must be finite and not negative");
  if (sigma_m == 0.0) return rest;
  const dynamics::LaunchFrame f = sim.launch_frame(rest);
  const double g1 = rng.normal(), g2 = rng.normal();
  return sim.rest_point_near(rest.surface + sigma_m * (g1 * f.e1 + g2 * f.e2));
}

namespace {

/// Bayes' rule with particle k's fix density exp(log_norm(k) − d_k² / 2σ_k²) (sigma(k) = σ_k).
template <typename Sigma, typename LogNorm>
double weigh(Belief& belief, const Eigen::Vector3d& fix, const Sigma& sigma, const LogNorm& log_norm) {
  const auto n = static_cast<Eigen::Index>(belief.particles.size());
  if (belief.weights.size() != n) throw InternalError("belief: particles and weights differ in number");
  // In logs, shifted by the largest: a fix far from every particle must not underflow to 0/0.
  Eigen::VectorXd log_w(n);
  double top = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double w = belief.weights(k), s = sigma(k);
    log_w(k) = w > 0.0 ? std::log(w) + log_norm(k) - (belief.particles[static_cast<std::size_t>(k)].surface - fix).squaredNorm() / (2.0 * s * s)
                       : -std::numeric_limits<double>::infinity();
    top = std::max(top, log_w(k));
  }
  if (!std::isfinite(top)) return top;
  double total = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) total += (belief.weights(k) = std::exp(log_w(k) - top));
  belief.weights /= total;
  return top + std::log(total);  // log Σ w_k exp(log_norm_k − d_k²/2σ_k²), before normalizing
}

}  // namespace

double update_belief(Belief& belief, const Eigen::Vector3d& fix, double sigma_m) {
  if (!(sigma_m > 0.0)) throw InputError("localization", "the fix's sigma must be positive");
  return weigh(belief, fix, [&](Eigen::Index) { return sigma_m; }, [](Eigen::Index) { return 0.0; });
}

double update_belief(Belief& belief, const Eigen::Vector3d& fix, const Eigen::VectorXd& sigma_m, double sigma_ref_m) {
  if (sigma_m.size() != static_cast<Eigen::Index>(belief.particles.size())) throw InternalError("belief: one sigma per particle expected");
  if (!(sigma_ref_m > 0.0) || !(sigma_m.minCoeff() > 0.0) || !sigma_m.allFinite()) throw InputError("localization", "every sigma must be positive and finite");
  return weigh(belief, fix, [&](Eigen::Index k) { return sigma_m(k); }, [&](Eigen::Index k) { return 2.0 * std::log(sigma_ref_m / sigma_m(k)); });
}

Eigen::VectorXd read_localization_map(const std::filesystem::path& path, Eigen::Index faces, double default_sigma_m) {
  if (!(default_sigma_m > 0.0) || !std::isfinite(default_sigma_m)) {
    throw InputError("--localization-sigma-m", "must be positive with a localization map (the sigma of facets the map does not list)");
  }
  const std::string text = core::read_file(path);
  Eigen::VectorXd sigma = Eigen::VectorXd::Constant(faces, default_sigma_m);
  std::vector<bool> seen(static_cast<std::size_t>(faces), false);
  std::istringstream in(text);
  std::string line;
  long number = 0;
  bool header = false;
  auto fail = [&](const std::string& what) { throw InputError(path.string(), "line " + std::to_string(number) + ": " + what); };
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    line = line.substr(first, line.find_last_not_of(" \t") - first + 1);
    if (!header) {
      if (line != "facet,sigma_m") fail("expected the header facet,sigma_m");
      header = true;
      continue;
    }
    const auto comma = line.find(',');
    if (comma == std::string::npos || line.find(',', comma + 1) != std::string::npos) fail("expected facet,sigma_m");
    auto trim = [](std::string x) {
      const auto b0 = x.find_first_not_of(" \t"), b1 = x.find_last_not_of(" \t");
      return b0 == std::string::npos ? std::string() : x.substr(b0, b1 - b0 + 1);
    };
    const std::string a = trim(line.substr(0, comma)), b = trim(line.substr(comma + 1));
    long long facet = 0;
    double s = 0.0;
    const auto [pa, ea] = std::from_chars(a.data(), a.data() + a.size(), facet);
    const auto [pb, eb] = std::from_chars(b.data(), b.data() + b.size(), s);
    if (ea != std::errc() || pa != a.data() + a.size()) fail("facet '" + a + "' is not an integer");
    if (eb != std::errc() || pb != b.data() + b.size()) fail("sigma_m '" + b + "' is not a number");
    if (facet < 0 || facet >= faces) fail("facet " + a + " is not one of the body's " + std::to_string(faces));
    if (!(s > 0.0) || !std::isfinite(s)) fail("sigma_m must be positive and finite [m]");
    if (seen[static_cast<std::size_t>(facet)]) fail("facet " + a + " is listed twice");
    seen[static_cast<std::size_t>(facet)] = true;
    sigma(static_cast<Eigen::Index>(facet)) = s;
  }
  if (!header) throw InputError(path.string(), "empty: expected the header facet,sigma_m");
  return sigma;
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
