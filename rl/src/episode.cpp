#include "hopnav/rl/episode.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "hopnav/core/error.hpp"
#include "hopnav/rl/evaluate.hpp"

namespace hopnav::rl {
namespace {

bool in_region(const Scenario& scenario, const Eigen::Vector3d& p) { return inside_any(scenario.goals, p) || inside_any(scenario.hazards, p); }

}  // namespace

EpisodeStarts::EpisodeStarts(const dynamics::HopSimulator& sim, const Scenario& scenario, const EvaluationOptions& options)
    : sim_(&sim), scenario_(&scenario), start_(sim.rest_point_near(scenario.start)), frame_(sim.launch_frame(start_)) {
  if (in_region(scenario, start_.surface)) {
    throw InputError(scenario.file, "scenario '" + scenario.name + "': the start point lies in a goal or hazard region");
  }
  if (!(options.start_radius_m >= 0.0) || !std::isfinite(options.start_radius_m)) throw InputError("evaluate", "the start radius must be finite and not negative");
  radius_m_ = options.start_radius_m;
  start_seed_ = options.seed ^ (options.validation ? core::stream_tag::kValidationStart : core::stream_tag::kEvaluationStart);
  if (options.starts.rows() > 0) {
    if (options.start_radius_m != 0.0) throw InputError("evaluate", "listed starts and a start radius exclude each other");
    for (Eigen::Index k = 0; k < options.starts.rows(); ++k) {
      listed_.push_back(sim.rest_point_near(options.starts.row(k).transpose()));
      if (in_region(scenario, listed_.back().surface)) throw InputError("evaluate", "listed start " + std::to_string(k) + " lies in a goal or hazard region");
    }
  }
}

dynamics::RestPoint EpisodeStarts::start(std::uint64_t r) const {
  if (!listed_.empty()) return listed_[r % listed_.size()];
  if (radius_m_ == 0.0) return start_;
  core::Rng rng(start_seed_, r);
  for (int k = 0; k < 100; ++k) {
    const double rho = radius_m_ * std::sqrt(rng.uniform()), phi = 2.0 * std::numbers::pi * rng.uniform();
    const dynamics::RestPoint p = sim_->rest_point_near(start_.surface + rho * (std::cos(phi) * frame_.e1 + std::sin(phi) * frame_.e2));
    if (!in_region(*scenario_, p.surface)) return p;
  }
  return start_;
}

Episode::Episode(const dynamics::HopSimulator& sim, const Scenario& scenario, const EvaluationOptions& options, const dynamics::RestPoint& start,
                 std::uint64_t r)
    : sim_(&sim),
      scenario_(&scenario),
      r_(r),
      hop_seed_(core::mix64(options.seed ^ (options.validation ? core::stream_tag::kValidationHops : core::stream_tag::kEvaluationHops))),
      max_hops_(static_cast<std::uint64_t>(options.max_hops)),
      policy_rng_(options.seed ^ (options.validation ? core::stream_tag::kValidationPolicy : core::stream_tag::kEvaluationPolicy), r),
      fix_rng_(options.seed ^ (options.validation ? core::stream_tag::kValidationFix : core::stream_tag::kEvaluationFix), r),
      rest_(start) {
  if (options.max_hops < 1) throw InputError("max_hops", "must be positive");
}

EpisodeStep Episode::step(const HopCommand& command) {
  if (over()) throw Error("episode " + std::to_string(r_) + " is over (" + to_string(event_) + "): reset before stepping again");
  if (!std::isfinite(command.psi_deg) || !(command.speed_m_s >= 0.0) || !std::isfinite(command.speed_m_s)) {
    throw InputError("step", "the command needs a finite heading and a finite, non-negative speed [m/s]");
  }
  EpisodeStep s;
  s.hop = sim_->hop(rest_, command.psi_deg, command.speed_m_s, hop_seed_, r_ * max_hops_ + static_cast<std::uint64_t>(hops_));
  ++hops_;
  time_s_ += s.hop.time_s;
  if (time_s_ > scenario_->horizon_s) {
    time_s_ = scenario_->horizon_s;
    s.event = HopEvent::timeout;
    s.reward = hop_reward(*scenario_, HopEvent::none, s.hop.time_s);
  } else {
    s.event = classify_hop(*scenario_, static_cast<std::uint8_t>(s.hop.outcome), s.hop.rest.surface, s.hop.contacts);
    s.reward = hop_reward(*scenario_, s.event, s.hop.time_s);
    if (s.event == HopEvent::none) {
      rest_ = s.hop.rest;
      if (static_cast<std::uint64_t>(hops_) >= max_hops_) s.event = HopEvent::timeout;
    }
  }
  event_ = s.event;
  return s;
}

}  // namespace hopnav::rl
