// hopnav evaluate BODY --scenario FILE[:NAME] --policy POLICY.h5|heuristic|random: Monte Carlo
// episodes and their statistics.
#include <nlohmann/json.hpp>

#include <cmath>
#include <optional>
#include <iostream>
#include <tuple>

#include <fmt/format.h>

#include "body_context.hpp"
#include "cli.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/rl/calibration.hpp"
#include "hopnav/rl/evaluate.hpp"
#include "hopnav/rl/localization.hpp"
#include "hopnav/rl/open_policy.hpp"
#include "hopnav/rl/risk.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/value_maps.hpp"

namespace hopnav::app {
namespace {

struct EvaluateArgs {
  std::string body, scenario, policy, json, samples, episodes, localization_map;
  ThreadsOption threads;
  PhysicsOptions physics;
  int runs = 1000;
  std::uint64_t seed = 1;
  int calibration_facets = 0, calibration_runs = 25;
  double cvar_alpha = 0.1;
  double localization_sigma_m = 0.0;
  int belief_particles = 32;
  std::string belief = "none";
};

std::vector<double> hours_of(const Eigen::VectorXd& seconds) {
  std::vector<double> h(static_cast<std::size_t>(seconds.size()));
  for (Eigen::Index i = 0; i < seconds.size(); ++i) h[static_cast<std::size_t>(i)] = seconds(i) / 3600.0;
  return h;
}

nlohmann::json number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
nlohmann::json interval(const rl::Estimate& e) { return {number(e.lo), number(e.hi)}; }

std::string pct(const rl::Estimate& e) { return fmt::format("{:.1f}% [{:.1f}, {:.1f}]", 100 * e.value, 100 * e.lo, 100 * e.hi); }
std::string hours(const rl::Estimate& e) {
  return std::isfinite(e.value) ? fmt::format("{:.2f} [{:.2f}, {:.2f}]", e.value, e.lo, e.hi) : std::string("-");
}

}  // namespace

Command add_evaluate(CLI::App& root) {
  auto a = std::make_shared<EvaluateArgs>();
  CLI::App* app = root.add_subcommand("evaluate", "Monte Carlo evaluation of a policy in a scenario (success, time, hazards, escapes)");
  app->add_option("body", a->body, "Body file from hopnav preprocess")->required();
  app->add_option("--scenario", a->scenario, "Scenario: FILE.toml[:NAME]")->required();
  app->add_option("--policy", a->policy, "POLICY.h5 from hopnav train, or heuristic, or random")->required();
  app->add_option("--runs", a->runs, "Episodes")->default_val(1000)->check(CLI::Range(1, 10000000));
  app->add_option("--seed", a->seed, "Seed: episode r is a pure function of (seed, r), apart from every training stream")->default_val(1);
  app->add_option("--json", a->json, "Also write the statistics as JSON here");
  app->add_option("--episodes", a->episodes, "Also write every episode as CSV here: run,event,time_s,hops (event: goal, hazard, escape, timeout)");
  app->add_option("--time-calibration", a->calibration_facets,
                  "Also check the policy's time map against rollouts from this many facets drawn by area (a trained policy only)")
      ->check(CLI::Range(1, 100000));
  app->add_option("--calibration-runs", a->calibration_runs, "Rollouts per facet of --time-calibration")->default_val(25)->check(CLI::Range(2, 100000));
  app->add_option("--cvar-alpha", a->cvar_alpha,
                  "Level of the CVaR of the time to goal reported (the mean of the worst alpha fraction of episodes, failures at the horizon)")
      ->default_val(0.1)
      ->check(CLI::Range(1e-6, 1.0));
  app->add_option("--localization-sigma-m", a->localization_sigma_m,
                  "The rover acts on a fix of where it rests, off by this [m] (isotropic on the surface, snapped to the nearest facet); "
                  "each hop is flown from the true rest point (0: the state is known)")
      ->default_val(0.0)
      ->check(CLI::Range(0.0, 1e9));
  app->add_option("--localization-map", a->localization_map,
                  "Per-facet localization sigma: CSV facet,sigma_m [m] (facets not listed: --localization-sigma-m, then > 0 required); "
                  "a fix is off by the sigma of the facet the rover rests on");
  app->add_option("--belief", a->belief,
                  "With --localization-sigma-m, a trained policy's use of the fixes: none (act on the latest fix) or qmdp (a particle "
                  "belief updated hop by hop, the action maximizing the belief's expected Q)")
      ->default_val("none")
      ->check(CLI::IsMember({"none", "qmdp"}));
  app->add_option("--belief-particles", a->belief_particles, "Particles of the --belief qmdp belief")->default_val(32)->check(CLI::Range(1, 100000));
  a->physics.add_to(*app);
  app->add_option("--samples", a->samples, "Fly the hop physics recorded in this sample file (for the heuristic and random policies; a trained policy carries its own)");
  a->threads.add_to(*app);
  return {app, [a] {
            if (a->belief != "none" && (a->policy == "heuristic" || a->policy == "random" || (a->localization_sigma_m == 0.0 && a->localization_map.empty()))) {
              throw InputError("--belief", "needs a trained policy and --localization-sigma-m > 0 (or --localization-map)");
            }
            if (!a->json.empty()) require_output_folder(a->json);
            if (!a->episodes.empty()) require_output_folder(a->episodes);
            if (a->calibration_facets > 0 && (a->policy == "heuristic" || a->policy == "random")) {
              throw InputError("--time-calibration", "needs a trained policy (the heuristic and random policies have no time map)");
            }
            ThreadLimit limit(a->threads.threads);
            const rl::Scenario scenario = rl::load_scenario(a->scenario);
            const auto body = surface_features::Body::open(a->body);
            rl::check_scenario_body(scenario, body->parameters().source_file);
            // A policy file is checked against the body before the (slow) simulator is built.
            std::unique_ptr<rl::PolicyFile> trained;
            if (a->policy != "heuristic" && a->policy != "random") {
              trained = std::make_unique<rl::PolicyFile>(rl::load_trained_policy(a->policy, *body, scenario));
            }
            Eigen::VectorXd sigma_map;
            if (!a->localization_map.empty()) {
              sigma_map = rl::read_localization_map(a->localization_map, body->mesh().num_faces(), a->localization_sigma_m);
              status(fmt::format("{}: localization sigma per facet, {:g} to {:g} m", a->localization_map, sigma_map.minCoeff(), sigma_map.maxCoeff()));
            }
            // The physics the policy's samples were flown with (or the sample file's, or the defaults),
            // with the options given applied; a trained policy refuses any other.
            dynamics::HopOptions hop_options;
            std::string physics_source;
            std::optional<dynamics::HopOptions> flown;  // the sample file's record, read once
            if (!a->samples.empty()) flown = dynamics::parse_hop_options(rl::read_sample_info(a->samples).hop_physics, a->samples);
            if (trained) {
              hop_options = dynamics::parse_hop_options(trained->hop_physics, a->policy);
              physics_source = a->policy;
            } else if (flown) {
              hop_options = *flown;
              physics_source = a->samples;
            }
            if (a->physics.given()) {
              const dynamics::HopOptions asked = a->physics.apply(hop_options);
              if (!physics_source.empty() && dynamics::describe(asked) != dynamics::describe(hop_options)) {
                throw InputError("--physics", "differs from the hop physics recorded in " + physics_source + " (" + dynamics::describe(hop_options) +
                                                  "); evaluate with the physics the policy was trained on, or re-run hopnav sample and train");
              }
              hop_options = asked;
            }
            if (trained && flown && dynamics::describe(*flown) != dynamics::describe(hop_options)) {
              throw InputError(a->samples, "was flown with other hop physics than " + a->policy + " was trained on");
            }
            const auto sim = simulator_of(*body, hop_options);
            std::unique_ptr<rl::Policy> policy = trained ? rl::make_trained_policy(*trained, a->policy, body, a->belief == "qmdp")
                                                         : rl::make_baseline_policy(a->policy, sim, *body, scenario);
            status(fmt::format("{}: scenario {} ({} goal, {} hazard regions), {} runs, seed {}, horizon {:.1f} h", a->policy, scenario.name,
                               scenario.goals.size(), scenario.hazards.size(), a->runs, a->seed, scenario.horizon_s / 3600.0));
            if (a->localization_sigma_m > 0.0 || sigma_map.size() > 0) {
              status(fmt::format("localization: fixes off by sigma = {} (the goal radius is {:g} m); the policy acts on {}",
                                 sigma_map.size() > 0 ? std::string("the map's, per facet") : fmt::format("{:g} m", a->localization_sigma_m),
                                 scenario.goals.front().radius_m,
                                 a->belief == "qmdp" ? fmt::format("a belief of {} particles (QMDP)", a->belief_particles) : "the latest fix"));
            }
            rl::EvaluationOptions options;
            options.runs = a->runs;
            options.seed = a->seed;
            options.localization_sigma_m = a->localization_sigma_m;
            options.localization_sigma_facet_m = sigma_map;
            options.belief_particles = a->belief_particles;
            const rl::Episodes episodes = rl::run_episodes(*sim, scenario, *policy, options);
            const rl::EvaluationSummary s = rl::summarize(episodes);
            std::cout << "| scenario | policy | runs | success | mean time (h) | median time (h) | hazard | escape | timeout | mean hops |\n"
                      << "|---|---|---|---|---|---|---|---|---|---|\n"
                      << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1f} [{:.1f}, {:.1f}] |\n", scenario.name, a->policy, s.runs,
                                     pct(s.success), hours(s.mean_time_h), hours(s.median_time_h), pct(s.hazard), pct(s.escape), pct(s.timeout),
                                     s.mean_hops.value, s.mean_hops.lo, s.mean_hops.hi);
            const rl::RiskSummary risk = rl::summarize_risk(episodes, s, scenario.horizon_s, a->cvar_alpha);
            std::cout << fmt::format("\nhazard {:.2f} % (upper 95 % bound {:.2f} %); time to goal with failures at the horizon ({:.1f} h): mean {:.2f} h, "
                                     "CVaR {:g} {:.2f} h\n",
                                     100.0 * risk.hazard, 100.0 * risk.hazard_hi, scenario.horizon_s / 3600.0, risk.mean_time_h, risk.alpha,
                                     risk.cvar_time_h);
            if (!a->episodes.empty()) {
              std::string csv = "run,event,time_s,hops\n";
              for (Eigen::Index r = 0; r < episodes.rows(); ++r) {
                csv += fmt::format("{},{},{:.17g},{}\n", r, rl::to_string(static_cast<rl::HopEvent>(episodes.event(r))), episodes.time_s(r),
                                   episodes.hops(r));
              }
              core::write_file_atomically(a->episodes, csv);
            }
            nlohmann::json calibration;
            if (a->calibration_facets > 0) {
              rl::TimeCalibrationOptions c;
              c.facets = a->calibration_facets;
              c.runs = a->calibration_runs;
              c.seed = a->seed;
              const rl::TimeCalibration t = rl::calibrate_time_map(*sim, scenario, *trained, rl::policy_feature_map(*trained, a->policy, body), body->mesh(), c);
              status(fmt::format("time map against rollouts from {} facets ({} runs each): median relative error {:.1f} %, pooled {:.1f} %",
                                 t.facet.size(), c.runs, 100.0 * t.median_relative_error, 100.0 * t.pooled_relative_error));
              calibration = {{"facets", t.facet.size()},
                             {"runs_per_facet", c.runs},
                             {"median_relative_error", t.median_relative_error},
                             {"pooled_relative_error", t.pooled_relative_error},
                             {"facet", std::vector<int>(t.facet.data(), t.facet.data() + t.facet.size())},
                             {"predicted_h", hours_of(t.predicted_s)},
                             {"measured_h", hours_of(t.measured_s)},
                             {"measured_se_h", hours_of(t.measured_se_s)}};
            }
            if (!a->json.empty()) {
              nlohmann::json j = {{"scenario", scenario.name}, {"policy", a->policy}, {"seed", a->seed}, {"runs", s.runs},
                                  {"horizon_h", scenario.horizon_s / 3600.0}, {"localization_sigma_m", a->localization_sigma_m}, {"localization_map", a->localization_map},
                                  {"belief", a->belief}, {"belief_particles", a->belief_particles}};
              // Each estimate as "<key>" and its interval as "<ci key>".
              const std::tuple<const char*, const char*, const rl::Estimate*> estimates[] = {
                  {"success", "success_ci", &s.success},           {"mean_time_h", "mean_time_ci", &s.mean_time_h},
                  {"median_time_h", "median_time_ci", &s.median_time_h}, {"hazard", "hazard_ci", &s.hazard},
                  {"escape", "escape_ci", &s.escape},              {"timeout", "timeout_ci", &s.timeout},
                  {"mean_hops", "mean_hops_ci", &s.mean_hops}};
              for (const auto& [key, ci_key, e] : estimates) {
                j[key] = number(e->value);
                j[ci_key] = interval(*e);
              }
              j["hazard_upper_95"] = number(risk.hazard_hi);
              j["time_to_goal_mean_h"] = number(risk.mean_time_h);  // failures at the horizon
              j["cvar_alpha"] = risk.alpha;
              j["time_to_goal_cvar_h"] = number(risk.cvar_time_h);
              if (!calibration.is_null()) j["time_calibration"] = calibration;
              core::write_file_atomically(a->json, j.dump(2) + "\n");
            }
          }};
}

}  // namespace hopnav::app
