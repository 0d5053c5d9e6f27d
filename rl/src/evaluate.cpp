#include "hopnav/rl/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tbb/parallel_for.h>
#include <vector>

#include "hopnav/core/error.hpp"
#include "hopnav/rl/episode.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/rl/localization.hpp"

namespace hopnav::rl {
namespace {

constexpr double kZ = 1.959963984540054;  // two-sided 95 %

Estimate wilson(Eigen::Index k, Eigen::Index n) {
  if (n == 0) return {std::nan(""), std::nan(""), std::nan("")};
  const double p = static_cast<double>(k) / static_cast<double>(n), nn = static_cast<double>(n), z2 = kZ * kZ;
  const double centre = (p + z2 / (2.0 * nn)) / (1.0 + z2 / nn);
  const double half = kZ * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn)) / (1.0 + z2 / nn);
  return {p, std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

Estimate mean_interval(const std::vector<double>& x) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (x.empty()) return {nan, nan, nan};
  double mean = 0.0;
  for (const double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  if (x.size() < 2) return {mean, nan, nan};
  double ss = 0.0;
  for (const double v : x) ss += (v - mean) * (v - mean);
  const double half = kZ * std::sqrt(ss / static_cast<double>(x.size() - 1) / static_cast<double>(x.size()));
  return {mean, mean - half, mean + half};
}

/// Median with the order statistics j, k such that P(x_(j) ≤ median ≤ x_(k)) ≈ 95 % (normal
/// approximation of the binomial).
Estimate median_interval(std::vector<double> x) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (x.empty()) return {nan, nan, nan};
  std::sort(x.begin(), x.end());
  const auto n = static_cast<double>(x.size());
  const double median = x.size() % 2 ? x[x.size() / 2] : 0.5 * (x[x.size() / 2 - 1] + x[x.size() / 2]);
  const double half = kZ * std::sqrt(n) / 2.0;
  const auto lo = static_cast<std::ptrdiff_t>(std::floor(n / 2.0 - half)) - 1;  // 0-based
  const auto hi = static_cast<std::ptrdiff_t>(std::ceil(n / 2.0 + half));
  const auto last = static_cast<std::ptrdiff_t>(x.size()) - 1;
  // Too few successes for a 95 % interval from order statistics: say so rather than clamp.
  if (lo < 0 || hi > last) return {median, nan, nan};
  return {median, x[static_cast<std::size_t>(lo)], x[static_cast<std::size_t>(hi)]};
}

}  // namespace

Estimate wilson_interval(Eigen::Index k, Eigen::Index n) { return wilson(k, n); }

Episodes run_episodes(const dynamics::HopSimulator& sim, const Scenario& scenario, const Policy& policy, const EvaluationOptions& options) {
  if (options.runs < 1 || options.max_hops < 1) throw InputError("--runs", "must be positive");
  if (options.first_run < 0) throw InputError("--runs", "the first run must not be negative");
  const EpisodeStarts starts(sim, scenario, options);
  const auto max_hops = static_cast<std::uint64_t>(options.max_hops);
  const double sigma = options.localization_sigma_m;
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) throw InputError("--localization-sigma-m", "must be finite and not negative");
  if (options.belief_particles < 1) throw InputError("--belief-particles", "must be positive");
  const Eigen::VectorXd& sigma_map = options.localization_sigma_facet_m;
  if (sigma_map.size() > 0) {
    if (sigma_map.size() != sim.scene().mesh().num_faces()) throw InputError("--localization-map", "needs one sigma per facet of the body");
    if (!(sigma_map.minCoeff() > 0.0) || !sigma_map.allFinite()) throw InputError("--localization-map", "every sigma must be positive and finite");
  }
  const bool localized = sigma > 0.0 || sigma_map.size() > 0;
  auto sigma_at = [&](const dynamics::RestPoint& p) { return sigma_map.size() > 0 ? sigma_map(p.facet) : sigma; };
  const bool tracks_belief = localized && policy.uses_belief();
  const std::uint64_t belief_seed =
      core::mix64(options.seed ^ (options.validation ? core::stream_tag::kValidationBelief : core::stream_tag::kEvaluationBelief));
  const auto particles = static_cast<std::uint64_t>(options.belief_particles);
  Episodes e;
  e.event.resize(options.runs);
  e.time_s.resize(options.runs);
  e.hops.resize(options.runs);
  std::vector<std::vector<Eigen::Vector3d>> visited(options.record_states ? static_cast<std::size_t>(options.runs) : 0);
  std::vector<std::vector<double>> at(visited.size());
  tbb::parallel_for(0, options.runs, [&](int r) {
    const auto run = static_cast<std::uint64_t>(options.first_run) + static_cast<std::uint64_t>(r);
    Episode episode(sim, scenario, options, starts.start(run), run);
    core::Rng& rng = episode.policy_rng();
    core::Rng& fix_rng = episode.fix_rng();
    Belief belief;
    HopCommand last;
    // The belief's prior given one fix and no history: the fix model around it.
    auto draw_belief = [&](const dynamics::RestPoint& fix) {
      belief.particles.clear();
      for (std::uint64_t k = 0; k < particles; ++k) belief.particles.push_back(noisy_fix(sim, fix, sigma_at(fix), fix_rng));
      belief.weights = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(particles), 1.0 / static_cast<double>(particles));
    };
    while (!episode.over()) {
      const dynamics::RestPoint& rest = episode.rest();
      const int hops = episode.hops();
      if (options.record_states) {
        visited[static_cast<std::size_t>(r)].push_back(rest.surface);
        at[static_cast<std::size_t>(r)].push_back(episode.time_s());
      }
      HopCommand cmd;
      if (!localized) {
        cmd = policy.act(rest, rng);
      } else {
        const dynamics::RestPoint fix = noisy_fix(sim, rest, sigma_at(rest), fix_rng);
        if (!tracks_belief) {
          cmd = policy.act(fix, rng);
        } else {
          if (hops == 0) {
            draw_belief(fix);
          } else {
            // Predict: every particle flies the last command; one the hop would have ended is ruled out (the episode goes on).
            for (std::uint64_t k = 0; k < particles; ++k) {
              dynamics::RestPoint& x = belief.particles[k];
              const dynamics::HopResult p =
                  sim.hop(x, last.psi_deg, last.speed_m_s, belief_seed, (run * max_hops + static_cast<std::uint64_t>(hops)) * particles + k);
              if (classify_hop(scenario, static_cast<std::uint8_t>(p.outcome), p.rest.surface, p.contacts) != HopEvent::none) {
                belief.weights(static_cast<Eigen::Index>(k)) = 0.0;
              } else {
                x = p.rest;
              }
            }
            // A belief that contradicts the fix (every particle, in effect, beyond 3σ) is redrawn from it.
            constexpr double kContradicted = -4.5;  // log-likelihood of the fix under the belief
            double log_likelihood = 0.0;
            if (sigma_map.size() == 0) {
              log_likelihood = update_belief(belief, fix.surface, sigma);
            } else {
              Eigen::VectorXd each(static_cast<Eigen::Index>(particles));
              for (std::uint64_t k = 0; k < particles; ++k) each(static_cast<Eigen::Index>(k)) = sigma_at(belief.particles[k]);
              log_likelihood = update_belief(belief, fix.surface, each, sigma_at(fix));
            }
            if (!(log_likelihood >= kContradicted)) {
              draw_belief(fix);
            } else {
              resample_belief(belief, fix_rng);
            }
          }
          cmd = policy.act_on_belief(belief, fix, rng);
        }
      }
      last = cmd;
      (void)episode.step(cmd);
    }
    e.event(r) = static_cast<std::uint8_t>(episode.event());
    e.time_s(r) = episode.time_s();
    e.hops(r) = episode.hops();
  });
  if (options.record_states) {
    std::size_t total = 0;
    for (const auto& v : visited) total += v.size();
    e.states.resize(static_cast<Eigen::Index>(total), 3);
    e.remaining_s.resize(static_cast<Eigen::Index>(total));
    Eigen::Index row = 0;
    for (std::size_t r = 0; r < visited.size(); ++r) {
      for (std::size_t k = 0; k < visited[r].size(); ++k, ++row) {
        e.states.row(row) = visited[r][k].transpose();
        e.remaining_s(row) = e.time_s(static_cast<Eigen::Index>(r)) - at[r][k];
      }
    }
  }
  return e;
}

EvaluationSummary summarize(const Episodes& episodes) {
  EvaluationSummary s;
  const Eigen::Index n = episodes.rows();
  s.runs = static_cast<int>(n);
  Eigen::Index counts[5] = {0, 0, 0, 0, 0};
  std::vector<double> times, hops;
  for (Eigen::Index i = 0; i < n; ++i) {
    ++counts[std::min<int>(episodes.event(i), 4)];
    if (episodes.event(i) == static_cast<std::uint8_t>(HopEvent::goal)) times.push_back(episodes.time_s(i) / 3600.0);
    hops.push_back(static_cast<double>(episodes.hops(i)));
  }
  s.success = wilson(counts[static_cast<int>(HopEvent::goal)], n);
  s.hazard = wilson(counts[static_cast<int>(HopEvent::hazard)], n);
  s.escape = wilson(counts[static_cast<int>(HopEvent::escape)], n);
  s.timeout = wilson(counts[static_cast<int>(HopEvent::timeout)], n);
  s.mean_time_h = mean_interval(times);
  s.median_time_h = median_interval(times);
  s.mean_hops = mean_interval(hops);
  return s;
}

}  // namespace hopnav::rl
