#pragma once
/// Per-vertex maps of a body and a learned policy (value, expected time to goal, best action,
/// slope, geopotential, roughness) for export and pictures.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "hopnav/mesh/textured_export.hpp"
#include "hopnav/viz/colormap.hpp"
#include "hopnav/viz/web_page.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/surface_features/body.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace hopnav::rl {

/// Throws InputError naming `policy_path` unless the policy was trained on this body (same mesh
/// digest and physics).
void check_policy_body(const PolicyFile& policy, const std::string& policy_path, const surface_features::BodyFile& body,
                       const std::string& body_path);

/// The policy's feature map rebuilt on the body (sharing its scene, keeping it alive); throws
/// InputError naming `policy_path` when its feature names differ from the file's.
std::shared_ptr<const surface_features::FeatureMap> policy_feature_map(const PolicyFile& policy, const std::string& policy_path,
                                                                       std::shared_ptr<const surface_features::Body> body);

/// V = clamp(max_a φᵀθ_a, 0, 1) for each row of `phi` (features at the vertices, FeatureMap::at_vertices),
/// and the best action.
void vertex_values(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& theta, Eigen::VectorXd& value,
                   Eigen::VectorXi& best_action);

/// Every per-vertex field, SI (column names carry the unit): with a policy value [–],
/// time_to_goal_s [s] = the policy's time model (expected time until the episode ends), best_action [index], best_psi_deg, best_speed_m_s; always
/// slope_deg, geopotential_m2_s2 (U_eff, U > 0) and roughness_<r>m_deg (normal spread per scale).
mesh::VertexFieldTable vertex_fields(const surface_features::SurfaceData& data, const surface_features::FeatureMap* features = nullptr,
                                     const PolicyFile* policy = nullptr);

/// One field chosen for display: values in display units, the colour-bar label and range.
struct DisplayField {
  std::string key;
  Eigen::VectorXd values;
  std::string label;
  viz::ColourRange range;
};

/// The display keys: value, time, action, psi, speed (need a policy), slope, geopotential,
/// roughness (the first scale). Time is shown in hours over [0, t_max], value over [0, 1],
/// heading over [0, 360) deg, the others over their range on the body. Throws InputError
/// (source "--field") for an unknown key or a policy field without a policy.
DisplayField display_field(const mesh::VertexFieldTable& fields, const std::string& key, const PolicyFile* policy);
/// The keys display_field accepts, comma-separated (for help texts).
const char* display_field_keys();

/// Every display field that applies (value, time, action, psi, speed with a policy; slope,
/// geopotential, roughness always), in display units, for the interactive page
/// (viz::value_map_page): the policy's fields first, value leading.
std::vector<viz::PageField> page_fields(const mesh::VertexFieldTable& fields, const PolicyFile* policy);

}  // namespace hopnav::rl
