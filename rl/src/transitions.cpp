#include "hopnav/rl/transitions.hpp"

#include <algorithm>
#include <cmath>

namespace hopnav::rl {

const char* to_string(HopEvent event) {
  switch (event) {
    case HopEvent::none: return "none";
    case HopEvent::goal: return "goal";
    case HopEvent::hazard: return "hazard";
    case HopEvent::escape: return "escape";
    case HopEvent::timeout: return "timeout";
  }
  return "?";
}

bool inside_any(const std::vector<surface_features::Site>& regions, const Eigen::Vector3d& p) {
  for (const surface_features::Site& r : regions) {
    if ((p - r.centre).squaredNorm() <= r.radius_m * r.radius_m) return true;
  }
  return false;
}

HopEvent classify_hop(const Scenario& scenario, std::uint8_t outcome, const Eigen::Vector3d& rest,
                      const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& contacts) {
  for (Eigen::Index c = 0; c < contacts.rows(); ++c) {
    if (inside_any(scenario.hazards, contacts.row(c).transpose())) return HopEvent::hazard;
  }
  if (outcome == 1) return HopEvent::escape;
  // Still moving at the per-hop cap (2) or after the bounce cap (3): not a failure. The MDP goes on
  // from the rest state nearest where the rover is, having paid the hop's time (−t/t_max), and that
  // state is classified like a rest point (a goal or hazard region it lies in ends the episode), so
  // no episode continues from inside a region and no sample's next state lies in one unlabelled.
  if (inside_any(scenario.hazards, rest)) return HopEvent::hazard;
  if (inside_any(scenario.goals, rest)) return HopEvent::goal;
  return HopEvent::none;
}

HopEvent classify_sample(const Scenario& scenario, const HopSamples& samples, Eigen::Index i) {
  const std::int64_t c0 = samples.contact_offsets[static_cast<std::size_t>(i)], c1 = samples.contact_offsets[static_cast<std::size_t>(i) + 1];
  return classify_hop(scenario, samples.outcome(i), samples.end.row(i).transpose(), samples.contacts.middleRows(c0, c1 - c0));
}

double hop_reward(const Scenario& scenario, HopEvent event, double time_s) {
  const double cost = -time_s / scenario.t_max_s;
  switch (event) {
    case HopEvent::goal: return cost + 1.0;
    case HopEvent::none: return cost;
    case HopEvent::hazard: return cost - scenario.hazard_penalty;
    // The rover is lost as surely off the body as in a hazard: under a raised hazard penalty an
    // escape must not become the cheap way out (a risk search with −1 per escape kept, at λ = 32, a
    // policy that left the body in 99.6 % of its runs).
    default: return cost - std::max(1.0, scenario.hazard_penalty);
  }
}

Transitions label_transitions(const HopSamples& samples, const Scenario& scenario) {
  std::vector<std::int64_t> keep;
  keep.reserve(static_cast<std::size_t>(samples.rows()));
  for (Eigen::Index i = 0; i < samples.rows(); ++i) {
    const Eigen::Vector3d s = samples.start.row(i).transpose();
    if (!inside_any(scenario.goals, s) && !inside_any(scenario.hazards, s)) keep.push_back(i);
  }
  const auto n = static_cast<Eigen::Index>(keep.size());
  Transitions t;
  t.resize(n);
  t.sample = keep;
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto i = static_cast<Eigen::Index>(keep[static_cast<std::size_t>(j)]);
    const HopEvent e = classify_sample(scenario, samples, i);
    t.start.row(j) = samples.start.row(i);
    t.next.row(j) = e == HopEvent::none ? samples.end.row(i) : samples.start.row(i);
    t.action(j) = samples.action(i);
    t.time_s(j) = samples.time_s(i);
    t.event(j) = static_cast<std::uint8_t>(e);
    t.reward(j) = hop_reward(scenario, e, samples.time_s(i));
  }
  return t;
}

void Transitions::resize(Eigen::Index n) {
  start.resize(n, 3);
  next.resize(n, 3);
  action.resize(n);
  reward.resize(n);
  time_s.resize(n);
  event.resize(n);
}

Transitions select_rows(const Transitions& t, const std::vector<Eigen::Index>& keep) {
  const auto n = static_cast<Eigen::Index>(keep.size());
  Transitions out;
  out.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Index i = keep[static_cast<std::size_t>(j)];
    out.start.row(j) = t.start.row(i);
    out.next.row(j) = t.next.row(i);
    out.action(j) = t.action(i);
    out.reward(j) = t.reward(i);
    out.time_s(j) = t.time_s(i);
    out.event(j) = t.event(i);
    out.sample.push_back(t.sample[static_cast<std::size_t>(i)]);
  }
  return out;
}

Eigen::VectorXd goal_radial_value(const Points3& states, const Scenario& scenario, double length_m) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(states.rows());
  for (Eigen::Index i = 0; i < states.rows(); ++i) {
    for (const surface_features::Site& g : scenario.goals) {
      const double outside = std::max(0.0, (states.row(i).transpose() - g.centre).norm() - g.radius_m);
      v(i) = std::max(v(i), std::exp(-outside / length_m));
    }
  }
  return v;
}

}  // namespace hopnav::rl
