#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "hopnav/core/error.hpp"
#include "hopnav/rl/fqi.hpp"
#include "hopnav/rl/risk.hpp"
#include "hopnav/rl/transitions.hpp"

using namespace hopnav;
using namespace hopnav::rl;

namespace {

Episodes episodes_of(const std::vector<std::pair<HopEvent, double>>& rows) {
  Episodes e;
  const auto n = static_cast<Eigen::Index>(rows.size());
  e.event.resize(n);
  e.time_s.resize(n);
  e.hops = Eigen::VectorXi::Ones(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    e.event(i) = static_cast<std::uint8_t>(rows[static_cast<std::size_t>(i)].first);
    e.time_s(i) = rows[static_cast<std::size_t>(i)].second * 3600.0;
  }
  return e;
}

}  // namespace

TEST(Risk, CvarCountsFailuresAtTheHorizonAndWeighsTheBoundaryEpisode) {
  // Goals after 1..8 h, one hazard (after 0.5 h) and one timeout; horizon 24 h.
  std::vector<std::pair<HopEvent, double>> rows;
  for (int h = 1; h <= 8; ++h) rows.emplace_back(HopEvent::goal, h);
  rows.emplace_back(HopEvent::hazard, 0.5);
  rows.emplace_back(HopEvent::timeout, 24.0);
  const Episodes e = episodes_of(rows);
  const RiskSummary a = summarize_risk(e, summarize(e), 24 * 3600.0, 0.1);
  EXPECT_DOUBLE_EQ(a.hazard, 0.1);
  EXPECT_DOUBLE_EQ(a.mean_time_h, (36.0 + 48.0) / 10.0);
  EXPECT_DOUBLE_EQ(a.cvar_time_h, 24.0);  // the worst 1 of 10
  EXPECT_GT(a.hazard_hi, 0.1);
  EXPECT_LT(a.hazard_hi, 0.5);
  // α = 0.25: the worst 2.5 episodes: 24, 24 and half of 8 h.
  EXPECT_NEAR(summarize_risk(e, summarize(e), 24 * 3600.0, 0.25).cvar_time_h, (24.0 + 24.0 + 0.5 * 8.0) / 2.5, 1e-12);
  EXPECT_NEAR(summarize_risk(e, summarize(e), 24 * 3600.0, 1.0).cvar_time_h, a.mean_time_h, 1e-12);  // α = 1: the mean
  EXPECT_THROW(summarize_risk(e, summarize(e), 24 * 3600.0, 0.0), Error);
  EXPECT_THROW(summarize_risk(e, summarize(e), 24 * 3600.0, 1.5), Error);
}

// Under a raised hazard penalty an escape costs as much as a hazard (the rover is lost either
// way); below λ = 1 it keeps the MDP's −1. The first risk search on a generated body without this
// kept a policy that escaped in 99.6 % of its runs.
TEST(Risk, AnEscapeIsNeverCheaperThanAHazardUnderAPenalty) {
  Scenario s;
  s.t_max_s = 8.0 * 3600.0;
  for (const double lambda : {0.5, 1.0, 2.0, 32.0}) {
    s.hazard_penalty = lambda;
    EXPECT_DOUBLE_EQ(hop_reward(s, HopEvent::hazard, 3600.0), -0.125 - lambda);
    EXPECT_DOUBLE_EQ(hop_reward(s, HopEvent::escape, 3600.0), -0.125 - std::max(1.0, lambda));
    EXPECT_DOUBLE_EQ(hop_reward(s, HopEvent::goal, 3600.0), 0.875);
    EXPECT_DOUBLE_EQ(hop_reward(s, HopEvent::none, 3600.0), -0.125);
  }
}

namespace {

// A candidate as train records it: validated, and (given confirm_hi) confirmed on as many runs.
RiskCandidate candidate(double lambda, int runs, double hazard, double hi, double success, double time_h, double confirm_hi = -1.0) {
  RiskCandidate c{lambda, "retrain", runs, hazard, hi, success, time_h};
  if (confirm_hi >= 0.0) {
    c.confirm_runs = runs;
    c.confirm_hazard = hazard;
    c.confirm_hazard_hi = confirm_hi;
    c.confirm_success = success;
  }
  return c;
}

}  // namespace

// Room for a test (since 0.16): the count a test may show, the rate at which a test shows the bound
// in half of its draws, and the pooled rule that keeps a candidate only below that rate.
TEST(Risk, RoomForATestKeepsOnlyCandidatesWhosePooledBoundIsUnderTheRateATestPassesAtHalfTheTime) {
  EXPECT_EQ(most_hazards(0.01, 2000), 11);  // 11 in 2000: bound 0.99 %; 12: 1.05 %
  EXPECT_LE(wilson_interval(11, 2000).hi, 0.01);
  EXPECT_GT(wilson_interval(12, 2000).hi, 0.01);
  EXPECT_EQ(most_hazards(1e-4, 2000), -1);  // even none bounds it at 0.19 %
  EXPECT_EQ(most_hazards(1.0, 50), 50);
  const double q = demonstrable_rate(0.01, 2000);
  // P(X ≤ 11) for X ~ Binomial(2000, q), by the pmf's recurrence (not the function's log sum).
  double pmf = std::pow(1.0 - q, 2000.0), cdf = pmf;
  for (int j = 1; j <= 11; ++j) {
    pmf *= (2000.0 - j + 1.0) / j * q / (1.0 - q);
    cdf += pmf;
  }
  EXPECT_NEAR(cdf, 0.5, 1e-9);
  // A binomial's median lies between floor and ceil of its mean: 11 < 2000 q < 12.
  EXPECT_GT(2000.0 * q, 11.0);
  EXPECT_LT(2000.0 * q, 12.0);
  EXPECT_EQ(demonstrable_rate(1e-4, 2000), 0.0);
  EXPECT_THROW(demonstrable_rate(0.01, 0), InputError);
  // Seed 3 under 0.15: 10 hazards in each stream's 2000 runs, each bound 0.92 % — kept without room,
  // not with it (20 in 4000: 0.77 % > q); 7 and 5 (seed 2) are kept either way.
  const RiskCandidate ten = candidate(1.41, 2000, 0.005, wilson_interval(10, 2000).hi, 0.995, 6.57, wilson_interval(10, 2000).hi);
  RiskCandidate seven = candidate(16.0, 2000, 0.0035, wilson_interval(7, 2000).hi, 0.997, 6.9);
  seven.confirm_runs = 2000;
  seven.confirm_hazard = 0.0025;
  seven.confirm_hazard_hi = wilson_interval(5, 2000).hi;
  seven.confirm_success = 0.998;
  EXPECT_TRUE(meets_hazard_bound(ten, 0.01));
  EXPECT_FALSE(meets_hazard_bound(ten, 0.01, q));
  EXPECT_TRUE(meets_hazard_bound(seven, 0.01, q));
  const std::vector<RiskCandidate> c = {candidate(1.0, 2000, 0.008, 0.013, 0.992, 5.62), ten, seven};
  EXPECT_EQ(choose_hazard_penalty(c, 0.01, 0.9 * 0.992).index, 1u);
  EXPECT_EQ(choose_hazard_penalty(c, 0.01, 0.9 * 0.992, q).index, 2u);
}

TEST(Risk, TheFastestArrivingCandidateWithinTheBoundOnBothStreamsIsChosen) {
  std::vector<RiskCandidate> c = {
      candidate(1.0, 2000, 0.06, 0.072, 0.94, 1.5),             // fastest, over the bound
      candidate(4.0, 2000, 0.004, 0.0085, 0.99, 2.1, 0.0080),   // within on both
      candidate(8.0, 2000, 0.001, 0.0035, 0.99, 1.9, 0.0040),   // within on both and faster: this one
      candidate(16.0, 2000, 0.004, 0.0085, 0.99, 1.7, 0.0125),  // faster still, but its confirmation breaks the bound
      candidate(32.0, 0, 0.0, 0.0, 1.0, 0.1),                   // never validated: ignored
  };
  EXPECT_FALSE(meets_hazard_bound(c[0], 0.01));
  EXPECT_TRUE(meets_hazard_bound(c[1], 0.01));
  EXPECT_FALSE(meets_hazard_bound(c[3], 0.01));
  EXPECT_FALSE(meets_hazard_bound(c[4], 0.01));
  EXPECT_FALSE(meets_hazard_bound(candidate(4.0, 2000, 0.004, 0.0085, 0.99, 2.1), 0.01));  // validated only: not kept for the bound
  RiskChoice k = choose_hazard_penalty(c, 0.01, 0.9 * 0.94);
  EXPECT_EQ(k.index, 2u);
  EXPECT_EQ(k.outcome, RiskOutcome::met);
  // A bound no candidate keeps: the one with the lowest validation bound, and said so.
  k = choose_hazard_penalty(c, 0.001, 0.0);
  EXPECT_EQ(k.outcome, RiskOutcome::not_met);
  EXPECT_EQ(k.index, 2u);  // (the never-flown one's bound of 0 is no figure)
  EXPECT_STREQ(risk_outcome_name(RiskOutcome::met), "met");
  EXPECT_STREQ(risk_outcome_name(RiskOutcome::not_met), "not met");
}

TEST(Risk, APolicyThatNoLongerArrivesIsKeptOnlyWhenNoArrivingOneKeepsTheBound) {
  // λ = 16 keeps the bound by never arriving (a ring of hazards round the goal): it is faster
  // than nothing only in the "failures at the horizon" sense, and an arriving candidate that
  // keeps the bound wins even when slower.
  std::vector<RiskCandidate> c = {
      candidate(1.0, 2000, 0.39, 0.41, 0.60, 10.0),
      candidate(16.0, 2000, 0.0, 0.0019, 0.0, 24.0, 0.0019),
  };
  RiskChoice k = choose_hazard_penalty(c, 0.01, 0.9 * 0.60);
  EXPECT_EQ(k.index, 1u);
  EXPECT_EQ(k.outcome, RiskOutcome::met_not_arriving);
  EXPECT_STREQ(risk_outcome_name(k.outcome), "met by no arriving candidate");
  c.push_back(candidate(4.0, 2000, 0.003, 0.0065, 0.58, 23.5, 0.0070));
  k = choose_hazard_penalty(c, 0.01, 0.9 * 0.60);
  EXPECT_EQ(k.index, 2u);
  EXPECT_EQ(k.outcome, RiskOutcome::met);
  c[2].mean_time_h = 24.5;  // arriving but slower than the one that does not arrive: still preferred
  EXPECT_EQ(choose_hazard_penalty(c, 0.01, 0.9 * 0.60).index, 2u);
  // A risk-neutral policy that never arrives makes min_success 0: a policy of 0 % success still does not arrive.
  EXPECT_EQ(choose_hazard_penalty({c[1]}, 0.01, 0.0).outcome, RiskOutcome::met_not_arriving);
  // No candidate keeps the bound: the worse of each one's bounds decides — λ = 4's validation bound
  // is the lowest, but its confirmation broke it.
  std::vector<RiskCandidate> none = {candidate(1.0, 2000, 0.02, 0.03, 0.95, 5.0), candidate(4.0, 2000, 0.004, 0.0085, 0.95, 6.0, 0.04),
                                     candidate(8.0, 2000, 0.01, 0.015, 0.95, 7.0)};
  k = choose_hazard_penalty(none, 0.01, 0.5);
  EXPECT_EQ(k.outcome, RiskOutcome::not_met);
  EXPECT_EQ(k.index, 2u);
  EXPECT_THROW(choose_hazard_penalty({}, 0.01, 0.0), InternalError);
}

// A small MDP whose constrained optimum is known. From S, a shortcut reaches the goal in one hop
// with probability 0.9 and a hazard with 0.1; a detour reaches M and then surely the goal, one
// hop each. Each hop costs 0.2 (t/t_max); γ = 0.99. Q(S, shortcut) = −0.2 + 0.9 − 0.1λ and
// Q(S, detour) = −0.2 + 0.99 · 0.8 = 0.592: the Lagrangian's policy switches at λ = 1.08. With a
// 2 h horizon (1 h per hop), the shortcut's time to goal with failures at the horizon is
// 0.9 · 1 + 0.1 · 2 = 1.1 h, the detour's 2 h: min time s.t. P(hazard) ≤ 0.05 is the detour,
// ≤ 0.2 the shortcut. FQI on the exact data, rewards from hop_reward, and the chooser must agree.
TEST(Risk, LagrangianSearchFindsTheConstrainedOptimumOfASmallMdp) {
  const int S = 0, M = 1, shortcut = 0, detour = 1;
  std::vector<RiskCandidate> candidates;
  std::vector<int> action_at_s;
  for (const double lambda : {1.0, 2.0, 4.0, 8.0}) {
    Scenario sc;
    sc.t_max_s = 5.0 * 3600.0;  // a 1 h hop costs 0.2
    sc.hazard_penalty = lambda;
    FqiData d;
    struct Row {
      int s, a, next;  // next: −1 goal, −2 hazard, else a state
    };
    std::vector<Row> rows;
    for (int k = 0; k < 9; ++k) rows.push_back({S, shortcut, -1});
    rows.push_back({S, shortcut, -2});
    for (int k = 0; k < 10; ++k) rows.push_back({S, detour, M});
    for (int a = 0; a < 2; ++a) {
      for (int k = 0; k < 10; ++k) rows.push_back({M, a, -1});
    }
    const auto n = static_cast<Eigen::Index>(rows.size());
    d.phi = Eigen::MatrixXd::Zero(n, 2);
    d.phi_next = Eigen::MatrixXd::Zero(n, 2);
    d.action.resize(n);
    d.reward.resize(n);
    d.terminal.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Row& r = rows[static_cast<std::size_t>(i)];
      d.phi(i, r.s) = 1.0;
      const HopEvent e = r.next == -1 ? HopEvent::goal : r.next == -2 ? HopEvent::hazard : HopEvent::none;
      d.phi_next(i, r.next >= 0 ? r.next : r.s) = 1.0;
      d.action(i) = r.a;
      d.reward(i) = hop_reward(sc, e, 3600.0);
      d.terminal(i) = e == HopEvent::none ? 0 : 1;
    }
    d.actions = 2;
    d.gamma = 0.99;
    d.value_min = -(lambda + 1.0);
    FqiOptions o;
    o.standardize = o.pooled_shrinkage = o.cross_fit = false;
    o.average_last = 1;
    o.ridge = 0.0;
    o.holdout_fraction = 0.0;
    o.tolerance = 1e-12;
    o.max_iterations = 1000;
    o.goal_radial_init = false;
    const FqiResult r = fitted_q_iteration(d, o);
    EXPECT_NEAR(r.theta(S, shortcut), 0.7 - 0.1 * lambda, 1e-9) << "λ = " << lambda;
    EXPECT_NEAR(r.theta(S, detour), -0.2 + 0.99 * 0.8, 1e-9) << "λ = " << lambda;
    const int a = r.theta(S, shortcut) > r.theta(S, detour) ? shortcut : detour;
    if (lambda == 1.0) {
      // The penalized critic from the risk-neutral policy (the shortcut): P_H(S, shortcut) = 0.1,
      // P_H(S, detour) = 0 (M then surely reaches the goal); greedy in Q − (λ − 1) P_H takes the
      // detour from λ = 2 (0.6 − 0.1 < 0.592), as the retrained Lagrangian does.
      Eigen::VectorXd in_hazard(n);
      for (Eigen::Index i = 0; i < n; ++i) in_hazard(i) = rows[static_cast<std::size_t>(i)].next == -2 ? 1.0 : 0.0;
      const Eigen::MatrixXd h = fit_hazard_to_end(d, in_hazard, r.theta, o);
      EXPECT_NEAR(h(S, shortcut), 0.1, 1e-9);
      EXPECT_NEAR(h(S, detour), 0.0, 1e-9);
      EXPECT_NEAR(h(M, 0), 0.0, 1e-9);
      for (const double l : {1.0, 2.0, 4.0}) {
        const Eigen::MatrixXd q = r.theta - (l - 1.0) * h;
        EXPECT_EQ(q(S, shortcut) > q(S, detour), l == 1.0) << "λ = " << l;
      }
    }
    action_at_s.push_back(a);
    // The policy's exact figures (as if validated with infinitely many runs).
    const double hazard = a == shortcut ? 0.1 : 0.0;
    candidates.push_back(candidate(lambda, 1000000, hazard, hazard, 1.0 - hazard, a == shortcut ? 0.9 * 1.0 + 0.1 * 2.0 : 2.0, hazard));
  }
  EXPECT_EQ(action_at_s, (std::vector<int>{shortcut, detour, detour, detour}));
  const RiskChoice tight = choose_hazard_penalty(candidates, 0.05, 0.85), loose = choose_hazard_penalty(candidates, 0.2, 0.85);
  ASSERT_EQ(tight.outcome, RiskOutcome::met);
  ASSERT_EQ(loose.outcome, RiskOutcome::met);
  EXPECT_EQ(candidates[tight.index].hazard_penalty, 2.0);  // the smallest λ that meets it: the detour
  EXPECT_EQ(candidates[loose.index].hazard_penalty, 1.0);  // the unconstrained policy already meets it
}
