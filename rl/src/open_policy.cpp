#include "hopnav/rl/open_policy.hpp"

#include <cmath>
#include <vector>

#include "hopnav/core/error.hpp"
#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/localization.hpp"
#include "hopnav/rl/value_maps.hpp"
#include "hopnav/surface_features/body.hpp"

namespace hopnav::rl {

std::unique_ptr<Policy> make_baseline_policy(const std::string& name, const std::shared_ptr<const dynamics::HopSimulator>& sim,
                                             const surface_features::Body& body, const Scenario& scenario) {
  const ActionGrid grid = default_action_grid(body.data(), scenario.headings, scenario.speeds);
  if (name == "random") return std::make_unique<RandomPolicy>(grid);
  if (name != "heuristic") throw InputError("--policy", "'" + name + "' is neither a policy file nor heuristic or random");
  std::vector<Eigen::Vector3d> goals;
  for (const auto& g : scenario.goals) goals.push_back(sim->rest_point_near(g.centre).surface);
  HeuristicOptions h;
  h.v_max_m_s = grid.v_max_m_s;
  return std::make_unique<HeuristicPolicy>(sim, goals, h);
}

void check_policy_scenario(const PolicyFile& trained, const std::string& path, const Scenario& scenario) {
  const std::vector<surface_features::Site> a = trained.sites, b = scenario.sites();
  bool same = a.size() == b.size();
  for (std::size_t i = 0; same && i < a.size(); ++i) {
    same = (a[i].centre - b[i].centre).norm() <= 1e-9 && std::abs(a[i].radius_m - b[i].radius_m) <= 1e-12;
  }
  if (!same) throw InputError(path, "was trained for scenario '" + trained.scenario + "', whose goals and hazards differ from '" + scenario.name + "'");
}

PolicyFile load_trained_policy(const std::string& path, const surface_features::Body& body, const Scenario& scenario) {
  PolicyFile trained = load_policy_file(path);
  check_policy_body(trained, path, body.file(), body.path().string());
  check_policy_scenario(trained, path, scenario);
  return trained;
}

std::unique_ptr<Policy> make_trained_policy(const PolicyFile& trained, const std::string& path, const std::shared_ptr<const surface_features::Body>& body,
                                            bool qmdp) {
  const auto features = policy_feature_map(trained, path, body);
  if (qmdp) return std::make_unique<QmdpPolicy>(features, trained.theta, trained.grid);
  return std::make_unique<LearnedPolicy>(features, trained.theta, trained.grid);
}

}  // namespace hopnav::rl
