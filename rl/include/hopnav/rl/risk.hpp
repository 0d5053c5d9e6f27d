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
};

/// The Lagrangian's choice: the fastest candidate (lowest mean_time_h; ties to the lower λ)
/// whose hazard_hi ≤ max_hazard; nullopt when none meets the bound.
std::optional<std::size_t> choose_hazard_penalty(const std::vector<RiskCandidate>& candidates, double max_hazard);

}  // namespace hopnav::rl
