// hopnav train BODY SAMPLES --scenario FILE[:NAME]: fitted Q-iteration on a hop dataset.
#include <unistd.h>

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
  std::string body, samples, scenario, features, out;
  ThreadsOption threads;
  int max_iterations = 0;
  double ridge = -1.0;
  bool quiet = false;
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
                  "Feature spec, or several separated by ';' to select the one with the lowest held-out Bellman error "
                  "(default: the scenario's)");
  app->add_option("--max-iterations", a->max_iterations, "Override the scenario's FQI iteration cap")->check(CLI::PositiveNumber);
  app->add_option("--ridge", a->ridge, "Override the scenario's FQI ridge (Tikhonov weight per sample)")->check(finite_number())
      ->check(CLI::NonNegativeNumber);
  app->add_option("--out", a->out, "Policy file to write (HDF5, layout in docs/formats.md)")->required();
  app->add_flag("--quiet", a->quiet, "No per-iteration lines");
  a->threads.add_to(*app);
  return {app, [a] {
            require_output_folder(a->out);
            ThreadLimit limit(a->threads.threads);
            rl::Scenario scenario = rl::load_scenario(a->scenario);
            if (a->max_iterations > 0) scenario.fqi.max_iterations = a->max_iterations;
            if (a->ridge >= 0.0) scenario.fqi.ridge = a->ridge;
            const auto body = surface_features::Body::open(a->body, {.cached_field = false});
            auto progress = [&](const std::string& spec, const rl::FqiIteration& it) {
              if (a->quiet || (it.iteration % 10 != 0 && it.iteration != 1)) return;
              status(fmt::format("{}: iteration {}: max |dtheta| {:.3e}, Bellman residual train {:.4f} held-out {:.4f} ({:.2f} s)", spec,
                                 it.iteration, it.max_delta, it.train_residual, it.holdout_residual, it.seconds));
            };
            rl::TrainOptions options;
            options.feature_specs = split_specs(a->features);
            options.status = status;
            const rl::PolicyFile p = rl::train_policy(body, std::filesystem::path(a->samples), scenario, options, progress);
            rl::save_policy_file(a->out, p);
            std::cout << "| features | count | iterations | train residual | held-out residual |\n|---|---|---|---|---|\n";
            for (const rl::FeatureCandidate& c : p.candidates) {
              std::cout << fmt::format("| {}{} | {} | {} | {:.4f} | {:.4f} |\n", c.spec, c.spec == p.features ? " (chosen)" : "", c.features,
                                       c.iterations, c.train_residual, c.holdout_residual);
            }
            const double v = p.start_value.empty() ? 0.0 : p.start_value.back();
            status(fmt::format("wrote {}: scenario {}, {} transitions, {} features, {} iterations ({}), V(start) {:.4f} "
                               "(t_max (1 - V) = {:.2f} h)",
                               a->out, p.scenario, p.transitions, p.feature_names.size(), p.history.size(),
                               p.converged ? "converged" : "iteration cap", v, p.t_max_s * (1.0 - v) / 3600.0));
          }};
}

}  // namespace hopnav::app
