// hopnav train BODY SAMPLES --scenario FILE[:NAME]: fitted Q-iteration on a hop dataset.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "cli.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/tri_mesh.hpp"

#include "hopnav/rl/train.hpp"
#include "hopnav/surface_features/body.hpp"

namespace hopnav::app {
namespace {

struct TrainArgs {
  std::string body, samples, scenario, features, kernel_features, out;
  std::vector<double> ridges;
  ThreadsOption threads;
  int max_iterations = 0;
  double ridge = -1.0;
  int validation_runs = 200;
  std::uint64_t validation_seed = 1;
  bool quiet = false, plain = false;
  std::vector<std::string> learners;
  double max_hazard = -1.0;
};

std::vector<std::string> split_specs(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string s; std::getline(in, s, ';');) {
    if (!s.empty()) out.push_back(s);
  }
  return out;
}

}  // namespace

Command add_train(CLI::App& root) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* app = root.add_subcommand("train", "Learn a hop policy for a scenario by fitted Q-iteration on a hop dataset");
  app->add_option("body", a->body, "Body file from hopnav preprocess")->required();
  app->add_option("samples", a->samples, "Hop dataset from hopnav sample (same body)")->required();
  app->add_option("--scenario", a->scenario, "Scenario: FILE.toml[:NAME]")->required();
  app->add_option("--features", a->features,
                  "Feature spec, or several separated by ';' to select among by validation rollouts "
                  "(default: the scenario's feature_candidates)");
  app->add_option("--kernel-features", a->kernel_features,
                  "The kernel averager's feature spec, or several separated by ';' (default: the scenario's kernel_features)");
  app->add_option("--max-iterations", a->max_iterations, "Override the scenario's FQI iteration cap")->check(CLI::PositiveNumber);
  app->add_option("--ridge", a->ridge, "Train with this one ridge (Tikhonov weight per sample, unit feature variance) instead of the "
                                       "scenario's ridge_candidates")->check(finite_number())
      ->check(CLI::NonNegativeNumber);
  app->add_option("--ridges", a->ridges, "Several ridges separated by ';' to select among (instead of the scenario's ridge_candidates)")
      ->delimiter(';')
      ->check(finite_number())
      ->check(CLI::NonNegativeNumber);
  app->add_option("--validation-runs", a->validation_runs,
                  "Validation rollouts per candidate, half from the start and half within 3 goal radii of it (0: select by held-out "
                  "Bellman residual)")->default_val(200)->check(CLI::Range(0, 1000000));
  app->add_option("--validation-seed", a->validation_seed, "Seed of the validation rollouts (a stream domain evaluate never uses)")->default_val(1);
  app->add_flag("--plain-fqi", a->plain, "The reference work's least-squares FQI (no standardization, pooled shrinkage, cross-fitting or "
                                         "averaging): an ablation");
  app->add_option("--learners", a->learners,
                  "Learners to select among, comma-separated: robust, plain, lspi, kernel (the averager on kernel_features; default: the scenario's)")
      ->delimiter(',')
      ->check(CLI::IsMember({"robust", "plain", "lspi", "kernel"}));
  app->add_option("--max-hazard", a->max_hazard,
                  "Bound on P(hazard) from the start, a fraction (e.g. 0.01): the selected candidate is retrained at the scenario's "
                  "hazard_penalties (ascending until one meets the bound; docs/learning.md \"Risk\") and the fastest that still reaches "
                  "the goal and whose upper 95 % bound meets it on validation rollouts and again on a confirmation stream is kept "
                  "(default: the scenario's max_hazard; 0: no bound)")
      ->check(CLI::Range(0.0, 0.999));
  app->add_option("--out", a->out, "Policy file to write (HDF5, layout in docs/formats.md)")->required();
  app->add_flag("--quiet", a->quiet, "No per-iteration lines");
  a->threads.add_to(*app);
  return {app, [a] {
            require_output_folder(a->out);
            ThreadLimit limit(a->threads.threads);
            const rl::Scenario scenario = rl::load_scenario(a->scenario);
            const auto body = surface_features::Body::open(a->body);
            auto progress = [&](const std::string& spec, const rl::FqiIteration& it) {
              if (a->quiet || (it.iteration % 10 != 0 && it.iteration != 1)) return;
              status(fmt::format("{}: iteration {}: RMS dV(s') {:.3e}, max |dtheta| {:.3e}, Bellman residual train {:.4f} held-out {:.4f} "
                                 "({:.2f} s)",
                                 spec, it.iteration, it.value_delta, it.max_delta, it.train_residual, it.holdout_residual, it.seconds));
            };
            rl::TrainOptions options;
            options.feature_specs = split_specs(a->features);
            options.kernel_specs = split_specs(a->kernel_features);
            options.status = status;
            if (a->ridge >= 0.0) options.ridges = {a->ridge};
            options.ridges.insert(options.ridges.end(), a->ridges.begin(), a->ridges.end());
            options.validation_runs = a->validation_runs;
            options.validation_seed = a->validation_seed;
            options.learners = a->learners;
            options.max_hazard = a->max_hazard;
            options.max_iterations = a->max_iterations;
            options.plain_fqi = a->plain;
            const rl::PolicyFile p = rl::train_policy(body, std::filesystem::path(a->samples), scenario, options, progress);
            rl::save_policy_file(a->out, p);
            std::cout << "| features | learner | ridge | transitions | count | iterations | held-out residual | V(start) | validation runs | success | "
                         "lower bound | mean time (h) | plateau |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
            for (std::size_t i = 0; i < p.candidates.size(); ++i) {
              const rl::FeatureCandidate& c = p.candidates[i];
              // (A screening round's subsample is never the one kept.)
              const bool all_rows = c.transitions == 0 || c.transitions == p.transitions;
              const bool chosen = all_rows && c.neighbour_of < 0 && c.spec == p.features && c.ridge == p.fqi.ridge && c.learner == rl::learner_name(p.fqi);
              // The plateau column: the plateau bound a checked candidate competed with, or whose retrain this row is.
              const std::string plateau = c.neighbour_of >= 0 ? fmt::format("retrain of ridge {:g}", p.candidates[static_cast<std::size_t>(c.neighbour_of)].ridge)
                                          : std::isnan(c.plateau_lo) ? std::string()
                                                                     : fmt::format("{:.1f} %", 100.0 * c.plateau_lo);
              // A candidate that is an earlier retrain's fit again was promoted from it (the walk into a plateau).
              const bool promoted = c.neighbour_of < 0 && std::any_of(p.candidates.begin(), p.candidates.begin() + static_cast<std::ptrdiff_t>(i), [&](const rl::FeatureCandidate& e) {
                                      return e.neighbour_of >= 0 && e.spec == c.spec && e.learner == c.learner && e.transitions == c.transitions && e.ridge == c.ridge;
                                    });
              std::cout << fmt::format("| {}{} | {} | {:g} | {} | {} | {} | {:.4f} | {:.3f} | {} | {:.1f} % | {:.1f} % | {:.2f} | {} |\n", c.spec,
                                       chosen ? " (chosen)" : "", c.learner, c.ridge, c.transitions, c.features, c.iterations, c.holdout_residual,
                                       c.start_value, c.validation_runs, 100.0 * c.validation_success, 100.0 * c.validation_success_lo,
                                       c.validation_mean_time_h, promoted ? plateau + " (promoted retrain)" : plateau);
            }
            if (!p.risk_candidates.empty()) {
              std::cout << "\n| hazard penalty | method | hazard margin | validation runs | hazard | upper 95 % bound | success | mean time to goal (h, "
                           "failures at the horizon) | confirmation runs | hazard | upper 95 % bound | success | made from |\n"
                           "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
              for (const rl::RiskCandidate& c : p.risk_candidates) {
                const bool chosen = c.hazard_penalty == p.hazard_penalty && c.method == p.risk_method && c.margin == p.hazard_margin &&
                                    (c.base.empty() || c.base == rl::risk_base_name(p.features, rl::learner_name(p.fqi), p.fqi.ridge));
                std::cout << fmt::format("| {:g}{} | {} | {:g} | {} | {:.2f} % | {:.2f} % | {:.1f} % | {:.2f} | {} |", c.hazard_penalty,
                                         chosen ? " (chosen)" : "", c.method, c.margin, c.runs, 100.0 * c.hazard, 100.0 * c.hazard_hi,
                                         100.0 * c.success, c.mean_time_h, c.confirm_runs);
                std::cout << (c.confirm_runs == 0 ? std::string(" | | |")
                                                  : fmt::format(" {:.2f} % | {:.2f} % | {:.1f} % |", 100.0 * c.confirm_hazard,
                                                                100.0 * c.confirm_hazard_hi, 100.0 * c.confirm_success))
                          << " " << (c.base.empty() ? std::string("the selected candidate") : c.base) << " |\n";
              }
              if (p.risk_pooled_max < 1.0) {
                std::cout << fmt::format("\nA candidate keeps the bound where both streams' upper 95 % bounds are ≤ {:.2f} % and the two pooled "
                                         "≤ {:.3f} %: room for a test of {} runs (risk_test_runs).\n",
                                         100.0 * p.max_hazard, 100.0 * p.risk_pooled_max, p.risk_test_runs);
              }
              if (!p.risk_bound_met) {
                status(fmt::format("warning: no hazard penalty tried meets --max-hazard {:g} on validation and confirmation; {} holds the safest "
                                   "({:g}); try larger hazard_penalties in the scenario or more samples",
                                   p.max_hazard, a->out, p.hazard_penalty));
              } else if (p.risk_outcome != "met") {
                status(fmt::format("warning: --max-hazard {:g} is met only by policies that no longer reach the goal; {} holds the fastest of "
                                   "them ({:g}): the bound costs the goal in this scenario",
                                   p.max_hazard, a->out, p.hazard_penalty));
              }
            }
            const double v = p.start_value.empty() ? 0.0 : p.start_value.back();
            status(fmt::format("wrote {}: scenario {}, {} transitions, {} features, {} iterations ({}), V(start) {:.4f} "
                               "(expected time to the end of an episode from the start, by the time model: {:.2f} h)",
                               a->out, p.scenario, p.transitions, p.feature_names.size(), p.history.size(),
                               p.converged ? "converged" : "iteration cap", v, p.start_time_s / 3600.0));
          }};
}

}  // namespace hopnav::app
