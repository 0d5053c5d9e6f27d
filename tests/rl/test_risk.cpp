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

TEST(Risk, TheFastestCandidateWithinTheBoundIsChosen) {
  std::vector<RiskCandidate> c = {
      {1.0, "retrain", 2000, 0.06, 0.072, 0.94, 1.5},   // fastest, over the bound
      {4.0, "retrain", 2000, 0.004, 0.0085, 0.99, 2.1}, // within
      {8.0, "critic", 2000, 0.001, 0.0035, 0.99, 1.9},  // within and faster: this one
      {16.0, "retrain", 0, 0.0, 0.0, 1.0, 0.1},         // never validated: ignored
  };
  EXPECT_EQ(choose_hazard_penalty(c, 0.01), std::optional<std::size_t>(2));
  EXPECT_EQ(choose_hazard_penalty(c, 0.1), std::optional<std::size_t>(0));
  EXPECT_EQ(choose_hazard_penalty(c, 0.001), std::nullopt);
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
    candidates.push_back({lambda, "retrain", 1000000, hazard, hazard, 1.0 - hazard, a == shortcut ? 0.9 * 1.0 + 0.1 * 2.0 : 2.0});
  }
  EXPECT_EQ(action_at_s, (std::vector<int>{shortcut, detour, detour, detour}));
  const auto tight = choose_hazard_penalty(candidates, 0.05), loose = choose_hazard_penalty(candidates, 0.2);
  ASSERT_TRUE(tight && loose);
  EXPECT_EQ(candidates[*tight].hazard_penalty, 2.0);  // the smallest λ that meets it: the detour
  EXPECT_EQ(candidates[*loose].hazard_penalty, 1.0);  // the unconstrained policy already meets it
}
