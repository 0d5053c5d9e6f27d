#include "hopnav/rl/risk.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/rl/evaluate.hpp"
#include "hopnav/rl/transitions.hpp"

namespace hopnav::rl {

RiskSummary summarize_risk(const Episodes& episodes, const EvaluationSummary& summary, double horizon_s, double alpha) {
  if (!(alpha > 0.0 && alpha <= 1.0)) throw InputError("risk", "the CVaR level alpha must lie in (0, 1]");
  if (!(horizon_s > 0.0)) throw InputError("risk", "the horizon must be positive");
  RiskSummary r;
  r.alpha = alpha;
  const Eigen::Index n = episodes.rows();
  if (n == 0) {
    r.hazard = r.hazard_hi = r.mean_time_h = r.cvar_time_h = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  if (summary.runs != n) throw InternalError("summarize_risk: the summary is not of these episodes");
  std::vector<double> t(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool goal = static_cast<HopEvent>(episodes.event(i)) == HopEvent::goal;
    t[static_cast<std::size_t>(i)] = (goal ? std::min(episodes.time_s(i), horizon_s) : horizon_s) / 3600.0;
  }
  r.hazard = summary.hazard.value;
  r.hazard_hi = summary.hazard.hi;
  double sum = 0.0;
  for (const double x : t) sum += x;
  r.mean_time_h = sum / static_cast<double>(n);
  // The worst α·n episodes: whole ones, then the fraction of the next.
  std::sort(t.begin(), t.end(), std::greater<>());
  const double mass = alpha * static_cast<double>(n);
  double taken = 0.0, tail = 0.0;
  for (std::size_t i = 0; i < t.size() && taken < mass; ++i) {
    const double w = std::min(1.0, mass - taken);
    tail += w * t[i];
    taken += w;
  }
  r.cvar_time_h = tail / mass;
  return r;
}

std::string risk_base_name(const std::string& spec, const std::string& learner, double ridge) {
  return fmt::format("{} {} ridge {:g}", spec, learner, ridge);
}

bool faster(const RiskCandidate& a, const RiskCandidate& b) {
  return a.mean_time_h < b.mean_time_h || (a.mean_time_h == b.mean_time_h && a.hazard_penalty < b.hazard_penalty);
}

bool meets_hazard_bound(const RiskCandidate& c, double max_hazard, double pooled_max) {
  if (!(c.runs > 0 && c.hazard_hi <= max_hazard && c.confirm_runs > 0 && c.confirm_hazard_hi <= max_hazard)) return false;
  if (!(pooled_max < 1.0)) return true;
  const Eigen::Index k = hazard_count(c.hazard, c.runs) + hazard_count(c.confirm_hazard, c.confirm_runs);
  return wilson_interval(k, static_cast<Eigen::Index>(c.runs) + c.confirm_runs).hi <= pooled_max;
}

Eigen::Index hazard_count(double rate, int runs) { return static_cast<Eigen::Index>(std::llround(rate * runs)); }

Eigen::Index most_hazards(double bound, Eigen::Index runs) {
  if (runs <= 0) throw InputError("risk", "a run count must be positive");
  // The Wilson upper end grows with the count: the last count at or under the bound, by bisection.
  Eigen::Index lo = -1, hi = runs + 1;  // wilson(lo) ≤ bound (lo = −1: vacuously), wilson(hi) > bound
  while (hi - lo > 1) {
    const Eigen::Index mid = lo + (hi - lo) / 2;
    (mid <= runs && wilson_interval(mid, runs).hi <= bound ? lo : hi) = mid;
  }
  return lo;
}

double demonstrable_rate(double max_hazard, int test_runs) {
  if (test_runs <= 0) throw InputError("risk", "risk_test_runs must be positive here");
  const Eigen::Index k = most_hazards(max_hazard, test_runs);
  if (k < 0) return 0.0;
  const double n = test_runs;
  // log C(n, j) for j ≤ k, once: the bisection below evaluates the CDF a hundred times.
  std::vector<double> log_choose(static_cast<std::size_t>(k) + 1);
  for (Eigen::Index j = 0; j <= k; ++j) {
    const double x = static_cast<double>(j);
    log_choose[static_cast<std::size_t>(j)] = std::lgamma(n + 1.0) - std::lgamma(x + 1.0) - std::lgamma(n - x + 1.0);
  }
  // P(X ≤ k) for X ~ Binomial(n, q), summed in logs (no library here has the binomial CDF: Eigen
  // and the standard library do not, and Boost is not a dependency); it falls as q grows.
  auto cdf = [&](double q) {
    double sum = 0.0;
    for (Eigen::Index j = 0; j <= k; ++j) {
      const double x = static_cast<double>(j);
      sum += std::exp(log_choose[static_cast<std::size_t>(j)] + x * std::log(q) + (n - x) * std::log1p(-q));
    }
    return sum;
  };
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) >= 0.5 ? lo : hi) = mid;
  }
  return lo;
}

const char* risk_outcome_name(RiskOutcome o) {
  switch (o) {
    case RiskOutcome::met:
      return "met";
    case RiskOutcome::met_not_arriving:
      return "met by no arriving candidate";
    case RiskOutcome::not_met:
      break;
  }
  return "not met";
}

RiskChoice choose_hazard_penalty(const std::vector<RiskCandidate>& candidates, double max_hazard, double min_success, double pooled_max) {
  if (candidates.empty()) throw InternalError("choose_hazard_penalty: no candidate");
  auto fastest = [&](const std::function<bool(const RiskCandidate&)>& eligible) {
    std::optional<std::size_t> best;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      const RiskCandidate& c = candidates[k];
      if (!eligible(c)) continue;
      if (!best || faster(c, candidates[*best])) best = k;
    }
    return best;
  };
  // (A policy that never reaches the goal does not arrive, whatever min_success is.)
  if (const auto k = fastest([&](const RiskCandidate& c) { return meets_hazard_bound(c, max_hazard, pooled_max) && c.success >= min_success && c.success > 0.0; })) {
    return {*k, RiskOutcome::met};
  }
  if (const auto k = fastest([&](const RiskCandidate& c) { return meets_hazard_bound(c, max_hazard, pooled_max); })) {
    return {*k, RiskOutcome::met_not_arriving};
  }
  // The worse of a candidate's two bounds: one that passed validation and failed confirmation
  // owes its low validation bound partly to luck (a candidate never flown has no bound).
  auto bound = [](const RiskCandidate& c) { return c.confirm_runs > 0 ? std::max(c.hazard_hi, c.confirm_hazard_hi) : c.hazard_hi; };
  std::optional<std::size_t> safest;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    if (candidates[k].runs > 0 && (!safest || bound(candidates[k]) < bound(candidates[*safest]))) safest = k;
  }
  return {safest.value_or(0), RiskOutcome::not_met};
}

}  // namespace hopnav::rl
