// hopnav demo: the whole pipeline — preprocess, sample, train, evaluate, export, render — on a
// body hopnav makes itself (or the user's shape model), with scenarios placed by rule. Every
// stage is the hopnav command a user would type, run in this process and printed first.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "commands.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/version.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/reachability.hpp"
#include "hopnav/rl/site_rules.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace hopnav::app {
namespace {

struct DemoArgs {
  std::string shape, out = "hopnav_demo";
  UnitsOption units;
  ThreadsOption threads;
  double density = 1900.0, period_hours = 12.1324;
  long long samples = 0;
  int runs = 0, faces = 0;
  std::uint64_t seed = 1;
  bool quick = false;
  double focus_share = 0.125;
  FocusSitesOption focus_sites;
};

/// Sends std::cout to a log file while the stages run (their tables would bury the demo's own).
class StdoutTo {
 public:
  explicit StdoutTo(const std::filesystem::path& path) : file_(path, std::ios::app), old_(std::cout.rdbuf(file_.rdbuf())) {}
  ~StdoutTo() { std::cout.rdbuf(old_); }
  StdoutTo(const StdoutTo&) = delete;
  StdoutTo& operator=(const StdoutTo&) = delete;

 private:
  std::ofstream file_;
  std::streambuf* old_;
};

std::string quoted(const std::vector<std::string>& args) {
  std::string s = "hopnav";
  for (const auto& a : args) s += " " + (a.find_first_of(" \t'\"") == std::string::npos ? a : "'" + a + "'");
  return s;
}

/// Evaluation runs of a scenario with a risk bound (at least; --runs when larger).
constexpr int kRiskRuns = 2000;

struct Row {
  std::string scenario, policy;
  nlohmann::json r;
};

std::string pct(const nlohmann::json& r, const char* key) { return fmt::format("{:.1f} %", 100.0 * r[key].get<double>()); }
std::string hours(const nlohmann::json& r, const char* key) {
  return r[key].is_null() ? "–" : fmt::format("{:.2f}", r[key].get<double>());
}

/// Learned is at least as good as the heuristic (issue 19's criterion): a success rate no lower,
/// or, where the 95 % interval of the difference in success (Newcombe's hybrid score interval
/// from the two Wilson intervals) includes 0, a mean time of successes no worse.
bool not_worse(const nlohmann::json& learned, const nlohmann::json& heuristic) {
  const double ls = learned["success"].get<double>(), hs = heuristic["success"].get<double>();
  if (ls >= hs) return true;
  const double l_hi = learned["success_ci"][1].get<double>(), h_lo = heuristic["success_ci"][0].get<double>();
  const double diff = ls - hs;
  const double hi = diff + std::sqrt((l_hi - ls) * (l_hi - ls) + (hs - h_lo) * (hs - h_lo));
  if (hi < 0.0 || learned["mean_time_h"].is_null()) return false;
  return heuristic["mean_time_h"].is_null() || learned["mean_time_h"].get<double>() <= heuristic["mean_time_h"].get<double>();
}

}  // namespace

Command add_demo(CLI::App& root) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* app = root.add_subcommand("demo", "The whole pipeline on a built-in Itokawa-like body (or --shape): preprocess, sample, train, "
                                              "evaluate, export, render");
  app->add_option("--shape", a->shape, "Your shape model instead of the built-in contact binary (scenarios placed by the same rule)");
  app->add_option("--out", a->out, "Folder for everything the demo writes")->default_val("hopnav_demo");
  app->add_option("--density", a->density, "Bulk density [kg/m^3]")->check(finite_number())->default_val(1900.0)->check(CLI::PositiveNumber);
  app->add_option("--period-hours", a->period_hours, "Rotation period about +z [h]")->check(finite_number())->default_val(12.1324)
      ->check(CLI::NonNegativeNumber);
  app->add_option("--samples", a->samples, "Hops in the dataset (default 300000; --quick 20000)")->check(CLI::Range(1000LL, 100000000LL));
  app->add_option("--runs", a->runs, "Evaluation runs per policy and scenario (default 1000; --quick 100)")->check(CLI::Range(10, 1000000));
  app->add_option("--faces", a->faces, "Faces of the built-in body (default 12288; --quick 1280)")->check(CLI::Range(320, 2000000));
  app->add_option("--seed", a->seed, "Seed of the dataset")->default_val(1);
  // Assumption, not a published figure: one eighth per start was the one value tried, on the
  // generated body whose hazard policy a uniform dataset misled (docs/learning.md "Focused data").
  app->add_option("--focus-share", a->focus_share,
                  "Share of the hops started within 3 goal radii of each scenario start and goal (rl::focus_regions; 0: area-uniform "
                  "starts, as the reference work drew them)")
      ->check(CLI::Range(0.0, 0.24))  // the placed scenarios have 2 starts and 2 goals: 4 balls, each < 1/4
      ->default_val(0.125);
  a->focus_sites.add_to(*app, "Where the focus balls lie: starts+goals, or starts (0.11's rule)");
  app->add_flag("--quick", a->quick, "A smoke run in about a minute: small body, dataset and evaluation");
  a->units.add_to(*app);
  a->threads.add_to(*app);
  return {app, [a] {
            const auto t0 = std::chrono::steady_clock::now();
            namespace fs = std::filesystem;
            const fs::path dir = a->out;
            std::error_code ec;
            fs::create_directories(dir, ec);
            if (ec || !fs::is_directory(dir)) throw InputError(a->out, "cannot create the output folder");
            const long long samples = a->samples > 0 ? a->samples : a->quick ? 20000 : 300000;
            const int runs = a->runs > 0 ? a->runs : a->quick ? 100 : 1000;
            const int faces = a->faces > 0 ? a->faces : a->quick ? 1280 : 12288;
            const std::string threads = std::to_string(a->threads.threads);
            // A rerun with the same options continues an interrupted demo: stages whose output
            // exists (every output is written whole, then renamed) are skipped, and sampling keeps
            // the chunks it had finished. Other options start over.
            // The stamp names the options and the user's shape file (size and modification time).
            std::string shape_id = "built-in";
            if (!a->shape.empty()) {
              core::require_regular_file(a->shape);
              shape_id = fmt::format("{} ({} bytes, modified {})", a->shape, fs::file_size(a->shape),
                                     fs::last_write_time(a->shape).time_since_epoch().count());
            }
            const std::string stamp = fmt::format("hopnav {} demo: shape {} units {} density {} period {} h samples {} runs {} faces {} seed {} quick {} focus {} at {}\n",
                                                  hopnav::kVersion, shape_id, a->units.text, a->density, a->period_hours, samples, runs, faces,
                                                  a->seed, a->quick, a->focus_share, a->focus_sites.text);
            const fs::path stamp_file = dir / "demo_options.txt";
            const bool resume = fs::exists(stamp_file) && core::read_file(stamp_file) == stamp;
            if (resume) {
              status("continuing the demo in " + dir.string() + " (same options): finished stages are skipped");
            } else {
              // Other options: nothing of an earlier demo in this folder may be taken for done.
              fs::remove(stamp_file, ec);
              for (const auto& entry : fs::directory_iterator(dir, ec)) {
                const std::string name = entry.path().filename().string();
                const bool ours = name == "body.obj" || name == "body.h5" || name == "scenarios.toml" || name.rfind("samples.h5", 0) == 0 ||
                                  name.rfind("policy_", 0) == 0 || name.rfind("evaluation_", 0) == 0 || name.rfind("value_", 0) == 0 ||
                                  name.rfind("fields_", 0) == 0 || name.rfind("table_", 0) == 0 || name.rfind("fig_", 0) == 0 ||
                                  name.rfind("results.", 0) == 0 || name == "stages.log";
                const bool users = !a->shape.empty() && fs::equivalent(entry.path(), a->shape, ec);
                if (ours && !users) fs::remove_all(entry.path(), ec);
              }
            }
            core::write_file_atomically(stamp_file, stamp);
            const fs::path log = dir / "stages.log";
            int step = 0;
            auto stage = [&](std::vector<std::string> args, const std::string& output) {
              ++step;
              if (resume && fs::exists(output)) {
                status(fmt::format("[{}] done before: {}", step, quoted(args)));
                return;
              }
              if (resume && args.front() == "sample") args.insert(args.end() - 2, "--resume");
              status(fmt::format("[{}] {}", step, quoted(args)));
              StdoutTo redirect(log);
              run_stage(args);
            };
            auto path = [&](const std::string& name) { return (dir / name).string(); };
            // 1. The body.
            std::string shape = a->shape;
            if (shape.empty()) {
              shape = path("body.obj");
              stage({"generate", "--kind", "contact-binary", "--faces", std::to_string(faces), "--out", shape}, shape);
            }
            std::vector<std::string> pre = {"preprocess", shape, "--density", fmt::format("{}", a->density), "--period-hours",
                                            fmt::format("{}", a->period_hours), "--eigenfunctions", a->quick ? "16" : "64",
                                            "--threads", threads, "--out", path("body.h5")};
            if (!a->shape.empty()) pre.insert(pre.end(), {"--units", a->units.text});
            stage(pre, path("body.h5"));
            // 2. Scenarios placed by rule, written as a scenario file a user can edit.
            std::vector<rl::Scenario> scenarios = rl::place_scenarios(*surface_features::Body::open(path("body.h5"), {.cached_field = false}));
            // One set of candidates for every scenario: train selects among them by validation rollouts.
            if (a->quick) {
              for (rl::Scenario& s : scenarios) {
                s.features = "geodesic-sites+geodesic-bearing+laplacian:15+slope+geopotential";
                s.feature_candidates = {s.features};
              }
            }
            const std::string placed = "Scenarios placed by hopnav demo's rule (rl::place_scenarios) on " + fs::path(shape).filename().string() +
                                       "; coordinates in metres, body frame.";
            core::write_file_atomically(path("scenarios.toml"), rl::scenarios_toml(scenarios, fs::path(shape).filename().string(), placed));
            status(fmt::format("[{}] scenarios placed by rule: {}", ++step, path("scenarios.toml")));
            // 3. Data, policies, evaluation.
            // Starts drawn more densely where the policies are judged: within the validation's
            // 3 goal radii of each scenario start.
            std::vector<std::string> sample = {"sample", path("body.h5"), "--n", std::to_string(samples), "--seed", std::to_string(a->seed),
                                               "--threads", threads, "--quiet"};
            if (a->focus_share > 0.0) sample.insert(sample.end(), {"--focus", path("scenarios.toml"), "--focus-share", fmt::format("{}", a->focus_share),
                                                                     "--focus-sites", a->focus_sites.text});
            sample.insert(sample.end(), {"--out", path("samples.h5")});
            stage(sample, path("samples.h5"));
            // 3b. Is each scenario feasible at all? (the fastest chain of observed hops; train prints it too)
            std::vector<std::string> feasibility;
            {
              const rl::HopSamples hops = rl::read_samples(path("samples.h5"));
              const auto facets = surface_features::Body::open(path("body.h5"), {.cached_field = false})->mesh().faces.rows();
              for (const rl::Scenario& s : scenarios) {
                const rl::Reachability r = rl::observed_reachability(hops, s, facets);
                feasibility.push_back(r.reachable ? fmt::format("{}: the fastest chain of observed hops reaches the goal in {} hop(s), {:.2f} h "
                                                                "(optimistic; horizon {:.0f} h){}",
                                                                s.name, r.hops, r.time_s / 3600.0, s.horizon_s / 3600.0,
                                                                r.time_s > s.horizon_s ? ": NOT feasible within the horizon" : "")
                                                  : fmt::format("{}: no chain of observed hops reaches the goal: the scenario may be "
                                                                "infeasible (or the dataset too small)",
                                                                s.name));
                status("feasibility: " + feasibility.back());
              }
              // The check's figures go into the scenario file too, where a user edits the sites.
              std::string comment = placed + "\nFeasibility on samples.h5 (rl::observed_reachability, optimistic):";
              for (const std::string& f : feasibility) comment += "\n  " + f;
              core::write_file_atomically(path("scenarios.toml"), rl::scenarios_toml(scenarios, fs::path(shape).filename().string(), comment));
            }
            std::vector<Row> rows;
            for (const rl::Scenario& s : scenarios) {
              const std::string ref = path("scenarios.toml") + ":" + s.name, policy = path("policy_" + s.name + ".h5");
              stage({"train", path("body.h5"), path("samples.h5"), "--scenario", ref, "--threads", threads, "--quiet", "--out", policy}, policy);
              for (const std::string& who : {policy, std::string("heuristic")}) {
                const std::string name = who == "heuristic" ? "heuristic" : "learned";
                const std::string json = path("evaluation_" + s.name + "_" + name + ".json");
                // A bounded scenario gets the runs that can confirm its bound: with none of 2000 runs in a
                // hazard the upper 95 % bound is 0.19 %, with 11 still ≤ 1 % (at 200 it cannot be below 1.9 %).
                const int n = s.max_hazard > 0.0 ? std::max(runs, kRiskRuns) : runs;
                std::vector<std::string> args = {"evaluate", path("body.h5"), "--scenario", ref, "--policy", who, "--samples", path("samples.h5"), "--runs",
                                                 std::to_string(n), "--seed", "20261213", "--threads", threads, "--json", json};
                // The learned policy's time map, checked against rollouts from sampled facets.
                if (name == "learned") args.insert(args.end(), {"--time-calibration", a->quick ? "24" : "40", "--calibration-runs", "40"});
                stage(args, json);
                std::ifstream in(json);
                rows.push_back({s.name, name, nlohmann::json::parse(in)});
              }
              // 4. What a researcher looks at and what a rover carries.
              stage({"export", path("body.h5"), "--policy", policy, "--texture-size", a->quick ? "512" : "2048", "--out",
                     path("value_" + s.name + ".glb")},
                    path("value_" + s.name + ".glb"));
              stage({"export", path("body.h5"), "--policy", policy, "--out", path("fields_" + s.name + ".ply")}, path("fields_" + s.name + ".ply"));
              stage({"export", path("body.h5"), "--policy", policy, "--out", path("table_" + s.name + ".h")}, path("table_" + s.name + ".h"));
              stage({"render", path("body.h5"), "--sites", ref, "--figure", "sites", "--out", path("fig_sites_" + s.name + ".png")},
                    path("fig_sites_" + s.name + ".png"));
            }
            const std::string up = path("policy_uphill.h5"), up_ref = path("scenarios.toml") + ":uphill";
            stage({"render", path("body.h5"), "--policy", up, "--sites", up_ref, "--figure", "convergence", "--size", "360x270", "--out",
                   path("fig_convergence_uphill.png")},
                  path("fig_convergence_uphill.png"));
            stage({"render", path("body.h5"), "--policy", up, "--sites", up_ref, "--figure", "hops", "--out", path("fig_hops_uphill.png")},
                  path("fig_hops_uphill.png"));
            // 5. The results.
            std::ostringstream md;
            md << "# hopnav demo results\n\nBody: `" << shape << "` (density " << a->density << " kg/m^3, period " << a->period_hours
               << " h); " << samples << " hops (seed " << a->seed << "); " << runs
               << " evaluation runs per row (seed 20261213). Times of successful runs, hours; 95 % intervals in the JSON.\n\n"
               << "| scenario | policy | success | mean time (h) | median time (h) | hazard | escape | timeout | mean hops |\n"
               << "|---|---|---|---|---|---|---|---|---|\n";
            nlohmann::json out = nlohmann::json::array();
            for (const Row& r : rows) {
              md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {:.1f} |\n", r.scenario, r.policy, pct(r.r, "success"),
                                hours(r.r, "mean_time_h"), hours(r.r, "median_time_h"), pct(r.r, "hazard"), pct(r.r, "escape"),
                                pct(r.r, "timeout"), r.r["mean_hops"].get<double>());
              nlohmann::json j = r.r;
              j["scenario"] = r.scenario;
              j["policy"] = r.policy;
              out.push_back(j);
            }
            md << "\n";
            nlohmann::json verdict;
            std::vector<std::string> warnings;
            for (std::size_t k = 0; k + 1 < rows.size(); k += 2) {
              const bool b = not_worse(rows[k].r, rows[k + 1].r);
              verdict[rows[k].scenario] = b;
              md << "- " << rows[k].scenario << ": learned at least as good as the heuristic: " << (b ? "yes" : "no") << "\n";
              if (!b) {
                warnings.push_back(fmt::format(
                    "warning: scenario {}: the learned policy is worse than the heuristic (success {:.1f} % vs {:.1f} %). Next steps: more "
                    "hops (--samples), more validation runs or candidates in {} (feature_candidates, ridge_candidates), or a check that "
                    "the goal is reachable in the horizon; the heuristic's result is the one to rely on here.",
                    rows[k].scenario, 100.0 * rows[k].r["success"].get<double>(), 100.0 * rows[k + 1].r["success"].get<double>(),
                    path("scenarios.toml")));
              }
            }
            // A bounded scenario: does the learned policy keep its bound on the test runs (and did train
            // find a hazard penalty that kept it on validation)?
            nlohmann::json risk;
            for (std::size_t k = 0; k + 1 < rows.size(); k += 2) {
              const rl::Scenario& sc = *std::find_if(scenarios.begin(), scenarios.end(), [&](const rl::Scenario& x) { return x.name == rows[k].scenario; });
              if (!(sc.max_hazard > 0.0)) continue;
              const rl::PolicyFile pf = rl::load_policy_file(path("policy_" + sc.name + ".h5"));
              const nlohmann::json& l = rows[k].r;
              const double hi = l["hazard_upper_95"].is_null() ? 1.0 : l["hazard_upper_95"].get<double>();
              const bool met = hi <= sc.max_hazard;
              risk[sc.name] = {{"max_hazard", sc.max_hazard},
                               {"hazard", l["hazard"]},
                               {"hazard_upper_95", l["hazard_upper_95"]},
                               {"runs", l["runs"]},
                               {"bound_met", met},
                               {"validation_bound_met", pf.risk_bound_met},
                               {"validation_outcome", pf.risk_outcome},
                               {"hazard_penalty", pf.hazard_penalty},
                               {"risk_method", pf.risk_method}};
              md << fmt::format("- {}: P(hazard) of the learned policy {:.2f} % (upper 95 % bound {:.2f} %, {} runs) against the bound {:.2f} %: {}; "
                                "train chose hazard penalty {:g} ({}); on train's own runs the bound was {}\n",
                                sc.name, 100.0 * l["hazard"].get<double>(), 100.0 * hi, l["runs"].get<int>(), 100.0 * sc.max_hazard,
                                met ? "met" : "NOT met", pf.hazard_penalty, pf.risk_method, pf.risk_outcome);
              if (pf.risk_outcome == "met by no arriving candidate") {
                warnings.push_back(fmt::format("warning: scenario {}: train kept the bound {:.2f} % only with a policy that no longer reaches "
                                               "the goal (none that arrives kept it): the bound costs the goal here. Next steps: a looser "
                                               "max_hazard, a longer horizon or more hops (--samples) in {}.",
                                               sc.name, 100.0 * sc.max_hazard, path("scenarios.toml")));
              }
              if (!met) {
                warnings.push_back(fmt::format("warning: scenario {}: the learned policy's hazard rate (upper 95 % bound {:.2f} %) does not meet its "
                                               "bound {:.2f} %. Next steps: more hops (--samples), larger hazard_penalties or more "
                                               "risk_validation_runs in {}; do not rely on this policy to keep the bound.",
                                               sc.name, 100.0 * hi, 100.0 * sc.max_hazard, path("scenarios.toml")));
              }
            }
            md << "\nTime maps against rollouts (expected time until the episode ends, at facets drawn by area; `hopnav evaluate "
                  "--time-calibration`):\n\n";
            nlohmann::json calibration;
            for (const Row& r : rows) {
              if (!r.r.contains("time_calibration")) continue;
              const nlohmann::json& c = r.r["time_calibration"];
              calibration[r.scenario] = {{"median_relative_error", c["median_relative_error"]}, {"pooled_relative_error", c["pooled_relative_error"]}};
              md << fmt::format("- {}: median relative error {:.1f} %, pooled {:.1f} % ({} facets x {} runs)\n", r.scenario,
                                100.0 * c["median_relative_error"].get<double>(), 100.0 * c["pooled_relative_error"].get<double>(),
                                c["facets"].get<int>(), c["runs_per_facet"].get<int>());
            }
            md << "\nFeasibility (rl::observed_reachability):\n\n";
            for (const std::string& f : feasibility) md << "- " << f << "\n";
            for (const std::string& w : warnings) md << "\n" << w << "\n";
            core::write_file_atomically(path("results.md"), md.str());
            core::write_file_atomically(path("results.json"), nlohmann::json{{"rows", out}, {"learned_not_worse", verdict}, {"time_calibration", calibration}, {"risk", risk}}.dump(2) + "\n");
            std::cout << md.str();
            for (const std::string& w : warnings) status(w);
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            status(fmt::format("demo finished in {:.0f} s; everything is in {}/:", seconds, dir.string()));
            for (const char* f : {"body.h5", "scenarios.toml", "samples.h5", "policy_*.h5", "evaluation_*.json", "results.md", "results.json",
                                  "value_*.glb", "fields_*.ply", "table_*.h", "fig_*.png", "stages.log"}) {
              status(std::string("  ") + (dir / f).string());
            }
          }};
}

}  // namespace hopnav::app
