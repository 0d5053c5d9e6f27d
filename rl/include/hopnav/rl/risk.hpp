#pragma once
/// Risk-bounded policies (issue 20): the figures of risk an evaluation reports, and the choice of
/// the hazard penalty λ of a constrained MDP solved by a Lagrangian (docs/learning.md, "Risk").
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "hopnav/rl/evaluate.hpp"

namespace hopnav::rl {

/// The time to goal with every failed episode (hazard, escape, timeout) counted at the horizon —
/// the convention of CVaR_α below — and the hazard rate's upper bound.
struct RiskSummary {
  double hazard = 0.0;        ///< fraction of episodes that ended in a hazard
  double hazard_hi = 0.0;     ///< upper end of its Wilson 95 % interval
  double mean_time_h = 0.0;   ///< mean time to goal [h], failures at the horizon
  double alpha = 0.1;
  /// CVaR_α of that time [h]: the mean of its worst α fraction (the upper tail; Rockafellar &
  /// Uryasev 2002, discrete form with the boundary episode weighted by its fraction). A static
  /// measure of the whole episode's time, not a nested (time-consistent) one.
  double cvar_time_h = 0.0;
};
/// `summary` is summarize(episodes) (its hazard rate and interval are taken, not recounted).
/// Throws InputError unless 0 < alpha ≤ 1 and horizon_s > 0; NaNs for no episodes.
RiskSummary summarize_risk(const Episodes& episodes, const EvaluationSummary& summary, double horizon_s, double alpha);

/// One hazard penalty λ tried for a risk bound (a hazard earns −λ instead of −1, everything else
/// as the MDP), with its validation rollouts from the scenario start. Two methods make a policy of
/// λ: "retrain" — the learner refitted on the rewards with −λ (the Lagrangian relaxation of the
/// constrained MDP, Altman 1999); "critic" — one policy-improvement step on the Lagrangian from
/// the risk-neutral policy π₀: greedy in Q_R − (λ − 1) P_H, Q_R the risk-neutral fit and P_H the
/// fitted probability of ending in a hazard under π₀ (fit_hazard_to_end; a penalized critic as in
/// reward-constrained policy optimization, Tessler et al. 2019). λ = 1 is π₀ itself ("retrain").
struct RiskCandidate {
  double hazard_penalty = 1.0;
  std::string method = "retrain";
  int runs = 0;
  double hazard = 0.0, hazard_hi = 0.0;  ///< rate and upper 95 % bound
  double success = 0.0;
  double mean_time_h = 0.0;  ///< failures at the horizon (RiskSummary::mean_time_h)
  /// The hazard radii of the labels it was trained on grew by this fraction (Scenario::hazard_margins;
  /// 0: the hazards as they are). Validation always flies the scenario's own hazards.
  double margin = 0.0;
  /// The candidate it was made from (risk_base_name: features, learner, ridge). Since 0.15 the
  /// search may start again from the other learner family's best candidate; empty (a file before
  /// 0.15): the policy's own.
  std::string base{};
  /// The confirmation (since 0.11): a candidate whose validation bound meets max_hazard is flown
  /// again from the start on a second stream, independent of the first and of evaluate's, so that
  /// the bound it is kept for is not the luck of the runs it was chosen on (the winner's curse of
  /// choosing among several λ on one stream). confirm_runs = 0: not flown.
  int confirm_runs = 0;
  double confirm_hazard = 0.0, confirm_hazard_hi = 0.0;  ///< its hazard rate and upper 95 % bound (fractions of runs)
  double confirm_success = 0.0;                          ///< fraction of its runs that reached the goal
};

/// How a risk candidate names the candidate it was made from: "SPEC LEARNER ridge R".
std::string risk_base_name(const std::string& spec, const std::string& learner, double ridge);

/// The chooser's order: a before b when its mean time to goal is lower, ties to the lower λ.
bool faster(const RiskCandidate& a, const RiskCandidate& b);

/// Whether candidate c keeps P(hazard) ≤ max_hazard: the upper 95 % bound of its hazard rate is
/// ≤ max_hazard on its validation runs and on its confirmation runs, and (where pooled_max < 1;
/// since 0.16) on the two pooled ≤ pooled_max (demonstrable_rate: room for a test).
bool meets_hazard_bound(const RiskCandidate& c, double max_hazard, double pooled_max = 1.0);

/// The hazards among `runs` runs of a stored rate (RiskCandidate::hazard × runs, rounded).
Eigen::Index hazard_count(double rate, int runs);

/// The most hazards `runs` runs can show with the upper end of their 95 % Wilson interval ≤ bound;
/// −1 where even none is too many (runs < about 3.84 / bound).
Eigen::Index most_hazards(double bound, Eigen::Index runs);

/// The hazard rate at which a test of test_runs runs shows an upper 95 % bound ≤ max_hazard in half
/// of such tests: the rate whose binomial distribution puts probability ½ on most_hazards(max_hazard,
/// test_runs) hazards or fewer; 0 where no count of test_runs runs meets max_hazard. Why: a policy
/// whose true rate is max_hazard fails nearly every test of the bound (its upper bound lies above
/// its rate); one kept where the pooled upper bound of its validation and confirmation runs is ≤
/// this rate passes such a test at least as often as not, with 95 % confidence (Itokawa `risk`,
/// dataset seeds 2 and 3 under 0.15: each stream's bound ≤ 1 %, 12 hazards in the 2000 test runs
/// where at most 11 give a bound ≤ 1 %).
double demonstrable_rate(double max_hazard, int test_runs);

/// How a risk bound came out (PolicyFile::risk_outcome).
enum class RiskOutcome {
  met,               ///< a candidate that still arrives keeps the bound
  met_not_arriving,  ///< only candidates that no longer arrive keep it: the bound costs the goal
  not_met,           ///< no candidate tried keeps it
};
const char* risk_outcome_name(RiskOutcome o);  ///< "met", "met by no arriving candidate", "not met"

/// The candidate kept for a risk bound, and how the bound came out.
struct RiskChoice {
  std::size_t index = 0;  ///< into the candidates chosen among
  RiskOutcome outcome = RiskOutcome::not_met;
};

/// The Lagrangian's choice among `candidates` (not empty): the fastest (lowest mean_time_h; ties to
/// the lower λ) of those that keep the bound (meets_hazard_bound, with pooled_max) and arrive — validation success
/// ≥ min_success (an absolute fraction in [0, 1]; train passes risk_healthy_success × the
/// risk-neutral policy's) and > 0; else the fastest that keeps the bound (met_not_arriving); else
/// the one flown whose worse bound (validation's, or confirmation's where flown) is lowest (not_met).
RiskChoice choose_hazard_penalty(const std::vector<RiskCandidate>& candidates, double max_hazard, double min_success, double pooled_max = 1.0);

}  // namespace hopnav::rl
