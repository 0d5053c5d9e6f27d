#include "hopnav/rl/value_maps.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/tri_mesh.hpp"
#include "hopnav/rl/fqi.hpp"

namespace hopnav::rl {

void check_policy_body(const PolicyFile& policy, const std::string& policy_path, const surface_features::BodyFile& body,
                       const std::string& body_path) {
  if (policy.body_digest != mesh::mesh_digest(body.data.mesh)) {
    throw InputError(policy_path, "was trained on another body than " + body_path + " (mesh digests differ)");
  }
  const std::string physics = surface_features::body_physics(body.parameters);
  if (policy.body_physics != physics) {
    throw InputError(policy_path, "was trained on a body with " + policy.body_physics + "; " + body_path + " has " + physics);
  }
}

std::shared_ptr<const surface_features::FeatureMap> policy_feature_map(const PolicyFile& policy, const std::string& policy_path,
                                                                       std::shared_ptr<const surface_features::Body> body) {
  auto map = std::make_shared<const surface_features::FeatureMap>(policy.features, std::move(body), policy.sites);
  if (map->names() != policy.feature_names) {
    throw InputError(policy_path, "its feature names differ from those '" + policy.features + "' gives on this body");
  }
  return map;
}

void vertex_values(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& theta, Eigen::VectorXd& value, Eigen::VectorXi& best_action) {
  greedy(phi, theta, value, best_action);
  value = value.cwiseMin(1.0);
}

namespace {
/// "2.5" → "2p5": PLY property names allow no '.'.
std::string scale_name(double r) {
  std::string s = fmt::format("{:g}", r);
  std::replace(s.begin(), s.end(), '.', 'p');
  return s;
}
}  // namespace

mesh::VertexFieldTable vertex_fields(const surface_features::SurfaceData& data, const surface_features::FeatureMap* features,
                                     const PolicyFile* policy) {
  const Eigen::Index n = data.mesh.num_vertices();
  std::vector<std::pair<std::string, Eigen::VectorXd>> columns;
  if (features != nullptr && policy != nullptr) {
    Eigen::VectorXd value;
    Eigen::VectorXi best;
    const Eigen::MatrixXd phi = features->at_vertices();  // once: every vertex's features
    vertex_values(phi, policy->theta, value, best);
    Eigen::VectorXd psi(n), speed(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      psi(i) = policy->grid.psi_deg(best(i));
      speed(i) = policy->grid.speed_m_s(best(i));
    }
    columns.emplace_back("value", value);
    // The time model (FQE of hop times under the policy), not t_max(1 − V): V discounts and
    // mixes in the hazard penalty, so t_max(1 − V) misreads time (issue 19: 5.7 h read, 3.15 h flown).
    columns.emplace_back("time_to_goal_s", expected_time(phi, policy->time_theta, best, policy->horizon_s, data.mesh.vertices, policy->time_correction));
    columns.emplace_back("best_action", best.cast<double>());
    columns.emplace_back("best_psi_deg", psi);
    columns.emplace_back("best_speed_m_s", speed);
  }
  columns.emplace_back("slope_deg", data.slope.slope_deg);
  columns.emplace_back("geopotential_m2_s2", data.slope.geopotential);
  for (Eigen::Index s = 0; s < data.roughness.normal_spread_deg.cols(); ++s) {
    const double r = s < static_cast<Eigen::Index>(data.scales_m.size()) ? data.scales_m[static_cast<std::size_t>(s)] : static_cast<double>(s);
    columns.emplace_back("roughness_" + scale_name(r) + "m_deg", data.roughness.normal_spread_deg.col(s));
  }
  mesh::VertexFieldTable t;
  t.values.resize(n, static_cast<Eigen::Index>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].second.size() != n) throw InputError("fields", "field " + columns[c].first + " has the wrong length");
    t.names.push_back(columns[c].first);
    t.values.col(static_cast<Eigen::Index>(c)) = columns[c].second;
  }
  return t;
}

const char* display_field_keys() { return "value, time, action, psi, speed, slope, geopotential, roughness"; }

DisplayField display_field(const mesh::VertexFieldTable& fields, const std::string& key, const PolicyFile* policy) {
  auto column = [&](const std::string& prefix) -> Eigen::VectorXd {
    for (std::size_t c = 0; c < fields.names.size(); ++c) {
      if (fields.names[c].rfind(prefix, 0) == 0) return fields.values.col(static_cast<Eigen::Index>(c));
    }
    throw InputError("--field", "'" + key + "' is not available here (value, time, action, psi and speed need --policy)");
  };
  DisplayField d;
  d.key = key;
  auto span = [&d] { d.range = {d.values.minCoeff(), d.values.maxCoeff()}; };
  if (key == "value") {
    d.values = column("value");
    d.label = "value V = max_a Q";
    d.range = {0.0, 1.0};
  } else if (key == "time") {
    d.values = column("time_to_goal_s") / 3600.0;
    d.label = "expected time to goal [h]";
    // Up to t_max, or to the longest time shown (at most the horizon) where that is longer.
    d.range = {0.0, policy != nullptr ? std::min(policy->horizon_s / 3600.0, std::max(policy->t_max_s / 3600.0, d.values.maxCoeff()))
                                      : d.values.maxCoeff()};
  } else if (key == "action") {
    d.values = column("best_action");
    d.label = "best action [index]";
    d.range = {0.0, policy != nullptr ? policy->grid.size() - 1.0 : d.values.maxCoeff()};
  } else if (key == "psi") {
    d.values = column("best_psi_deg");
    d.label = "best heading psi [deg]";
    d.range = {0.0, 360.0};
  } else if (key == "speed") {
    d.values = column("best_speed_m_s") * 100.0;
    d.label = "best hop speed [cm/s]";
    span();
  } else if (key == "slope") {
    d.values = column("slope_deg");
    d.label = "slope [deg]";
    d.range = {0.0, std::max(90.0, d.values.maxCoeff())};
  } else if (key == "geopotential") {
    d.values = column("geopotential_m2_s2");
    d.label = "geopotential U_eff [m^2/s^2]";
    span();
  } else if (key == "roughness") {
    d.values = column("roughness_");
    d.label = "roughness (normal spread) [deg]";
    span();
  } else {
    throw InputError("--field", "unknown field '" + key + "' (one of " + display_field_keys() + ")");
  }
  if (!d.values.allFinite()) throw InputError("--field", "field '" + key + "' has non-finite values");
  return d;
}

std::vector<viz::PageField> page_fields(const mesh::VertexFieldTable& fields, const PolicyFile* policy) {
  struct Key {
    const char* key;
    int decimals;
    bool needs_policy;
  };
  static const Key keys[] = {{"value", 3, true}, {"time", 2, true},  {"action", 0, true},       {"psi", 0, true},
                             {"speed", 2, true}, {"slope", 1, false}, {"geopotential", 6, false}, {"roughness", 1, false}};
  std::vector<viz::PageField> out;
  for (const Key& k : keys) {
    if (k.needs_policy && policy == nullptr) continue;
    const DisplayField d = display_field(fields, k.key, policy);
    out.push_back({d.key, d.label, d.values, d.range, k.decimals});
  }
  return out;
}

}  // namespace hopnav::rl
