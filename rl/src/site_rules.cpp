#include "hopnav/rl/site_rules.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <array>
#include <map>
#include <numbers>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/raycast/scene.hpp"

namespace hopnav::rl {
namespace {

/// Mean of `value` over the vertices within `radius` of each vertex (a uniform grid of cells of
/// that size; the 27 cells around a vertex's own hold every neighbour).
Eigen::VectorXd smoothed(const Points3& v, const Eigen::VectorXd& value, double radius) {
  const Eigen::Index n = v.rows();
  using Cell = std::array<long long, 3>;
  auto cell = [&](const Eigen::Vector3d& p) {
    return Cell{static_cast<long long>(std::floor(p.x() / radius)), static_cast<long long>(std::floor(p.y() / radius)),
                static_cast<long long>(std::floor(p.z() / radius))};
  };
  std::map<Cell, std::vector<Eigen::Index>> grid;
  for (Eigen::Index i = 0; i < n; ++i) grid[cell(v.row(i).transpose())].push_back(i);
  Eigen::VectorXd out(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = v.row(i).transpose();
    const Cell c = cell(p);
    double sum = 0.0;
    int count = 0;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(Cell{c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (const Eigen::Index j : it->second) {
            if ((v.row(j).transpose() - p).squaredNorm() <= radius * radius) {
              sum += value(j);
              ++count;
            }
          }
        }
      }
    }
    out(i) = count > 0 ? sum / count : value(i);
  }
  return out;
}

Scenario base_scenario(const std::string& name, const std::string& description) {
  Scenario s;
  s.name = name;
  s.description = description;
  s.features = "geodesic-sites+geodesic-bearing+laplacian:32+slope+geopotential";
  s.feature_candidates = {s.features, "geodesic-sites+geodesic-bearing+laplacian:63+slope+geopotential"};
  return s;
}

/// The risk scenario's ring (see place_scenarios): B's normal is the area-weighted normal of the
/// faces within the goal radius, so that one facet's tilt does not turn the ring.
Scenario risk_scenario(const mesh::TriMesh& m, const raycast::Scene& scene, const Eigen::Vector3d& D, const Eigen::Vector3d& B, double r_goal,
                       double R, const SiteRuleOptions& o) {
  std::vector<std::int32_t> near;
  scene.faces_within(B, r_goal, near);
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (const std::int32_t f : near) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)).transpose(), b = m.vertices.row(m.faces(f, 1)).transpose(),
                          c = m.vertices.row(m.faces(f, 2)).transpose();
    n += (b - a).cross(c - a);  // twice the area times the unit normal
  }
  if (!(n.norm() > 0.0)) throw InputError("sites", "no surface normal at the goal for the risk scenario");
  n.normalize();
  const Eigen::Vector3d to_d = (D - B) - (D - B).dot(n) * n;
  if (!(to_d.norm() > 0.0)) throw InputError("sites", "no tangent direction from the goal toward the start for the risk scenario");
  const Eigen::Vector3d u = to_d.normalized(), w = n.cross(u);
  Scenario s = base_scenario("risk", "the flat traverse with the goal behind a half ring of hazards facing the start: the fastest policy takes risk");
  s.start = D;
  s.goals = {{B, r_goal}};
  s.max_hazard = o.risk_max_hazard;
  const int k = o.risk_hazards;
  for (int i = 0; i < k; ++i) {
    const double angle = k == 1 ? 0.0 : std::numbers::pi * (-0.5 + static_cast<double>(i) / (k - 1));
    const Eigen::Vector3d p = B + 3.0 * r_goal * (std::cos(angle) * u + std::sin(angle) * w);
    Eigen::Index v = 0;
    (m.vertices.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&v);
    const Eigen::Vector3d c = m.vertices.row(v).transpose();
    if ((c - D).norm() < r_goal + 0.05 * R) throw InputError("sites", "the risk scenario's hazard ring reaches the start");
    s.hazards.push_back({c, r_goal});
  }
  return s;
}

}  // namespace

std::vector<Scenario> place_scenarios(const surface_features::Body& body, const SiteRuleOptions& o) {
  const surface_features::SurfaceData& data = body.data();
  const Points3& v = data.mesh.vertices;
  const Eigen::Index n = v.rows();
  if (n == 0 || data.slope.slope_deg.size() != n || data.slope.geopotential.size() != n) {
    throw InputError("sites", "the body file lacks per-vertex slope and geopotential");
  }
  if (!(o.smoothing_fraction > 0.0) || !(o.goal_radius_fraction > 0.0) || !(o.hazard_radius_fraction > 0.0) || !(o.traverse_fraction > 0.0) ||
      !(o.flat_slope_deg > 0.0 && o.flat_slope_deg < 90.0)) {
    throw InputError("sites", "rule fractions must be positive and the flat slope limit within (0, 90) deg");
  }
  const double R = mesh::mass_properties(data.mesh, 1.0).volume_equivalent_radius_m;
  if (!(R > 0.0)) throw InputError("sites", "the body has no positive volume");
  const Eigen::VectorXd slope = smoothed(v, data.slope.slope_deg, o.smoothing_fraction * R);
  const Eigen::VectorXd& U = data.slope.geopotential;
  std::vector<Eigen::Index> flat;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (slope(i) < o.flat_slope_deg) flat.push_back(i);
  }
  if (flat.size() < 2) {
    throw InputError("sites", fmt::format("no flat ground (smoothed slope below {:.0f} deg) to place the scenarios on", o.flat_slope_deg));
  }
  // D: the flattest vertex among the flat ones in the middle fifth of the levels.
  std::vector<double> levels(flat.size());
  for (std::size_t k = 0; k < flat.size(); ++k) levels[k] = U(flat[k]);
  std::vector<double> sorted = levels;
  std::sort(sorted.begin(), sorted.end());
  const double lo = sorted[sorted.size() * 2 / 5], hi = sorted[std::min(sorted.size() - 1, sorted.size() * 3 / 5)];
  Eigen::Index d = -1;
  for (const Eigen::Index i : flat) {
    if (U(i) >= lo && U(i) <= hi && (d < 0 || slope(i) < slope(d))) d = i;
  }
  // B: flat, at the traverse distance from D, at D's level.
  const Eigen::Vector3d D = v.row(d).transpose();
  Eigen::Index b = -1;
  for (const Eigen::Index i : flat) {
    const double dist = (v.row(i).transpose() - D).norm();
    if (std::abs(dist - o.traverse_fraction * R) > 0.1 * R) continue;
    if (b < 0 || std::abs(U(i) - U(d)) < std::abs(U(b) - U(d))) b = i;
  }
  if (b < 0) throw InputError("sites", "no flat vertex at the traverse distance from the flattest mid-level one");
  const Eigen::Vector3d B = v.row(b).transpose();
  const double r_goal = o.goal_radius_fraction * R;
  // C: on the surface 55 % of the way from D to B.
  const raycast::Scene& scene = *body.scene();
  const Eigen::Vector3d C = scene.closest_point(D + 0.55 * (B - D))->point;
  const double r_hazard =
      std::min({o.hazard_radius_fraction * R, (C - B).norm() - r_goal - 0.05 * R, (C - D).norm() - 0.05 * R});
  if (!(r_hazard > 0.02 * R)) throw InputError("sites", "the traverse is too short for a hazard between start and goal");
  // Uphill: from the deepest flat level to the highest potential energy that is not a cliff.
  Eigen::Index e = flat.front(), a = -1;
  for (const Eigen::Index i : flat) {
    if (U(i) > U(e)) e = i;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (slope(i) < std::max(20.0, o.flat_slope_deg) && (a < 0 || U(i) < U(a))) a = i;
  }
  const Eigen::Vector3d E = v.row(e).transpose(), A = v.row(a).transpose();
  if ((A - E).norm() < 3.0 * r_goal) throw InputError("sites", "the deepest and the highest levels are too close for an uphill scenario");

  std::vector<Scenario> out;
  Scenario flat_s = base_scenario("flat", "across flat ground at one level, no hazard");
  flat_s.start = D;
  flat_s.goals = {{B, r_goal}};
  out.push_back(flat_s);
  Scenario hazard = base_scenario("hazard", "the flat traverse with a hazard across the direct path");
  hazard.start = D;
  hazard.goals = {{B, r_goal}};
  hazard.hazards = {{C, r_hazard}};
  out.push_back(hazard);
  Scenario up = base_scenario("uphill", "from the deepest flat level to the highest potential energy");
  up.start = E;
  up.goals = {{A, r_goal}};
  out.push_back(up);
  if (o.risk_hazards > 0) out.push_back(risk_scenario(data.mesh, scene, D, B, r_goal, R, o));
  return out;
}

namespace {

/// The risk search's keys of s: all of them, or (with `than`) those that differ from it. (An
/// empty list is no value the reader takes: left out, it reads as the default.)
void write_risk_settings(std::ostream& o, const Scenario& s, const Scenario* than) {
  auto list = [&](const char* key, const std::vector<double>& v, const std::vector<double>* other) {
    if (v.empty() || (other && v == *other)) return;
    o << key << " = [";
    for (std::size_t k = 0; k < v.size(); ++k) o << (k ? ", " : "") << fmt::format("{}", v[k]);
    o << "]\n";
  };
  if (!than || s.hazard_penalty != than->hazard_penalty) o << fmt::format("hazard_penalty = {}\n", s.hazard_penalty);
  list("hazard_penalties", s.hazard_penalties, than ? &than->hazard_penalties : nullptr);
  list("hazard_margins", s.hazard_margins, than ? &than->hazard_margins : nullptr);
  if (!than || s.risk_validation_runs != than->risk_validation_runs) o << fmt::format("risk_validation_runs = {}\n", s.risk_validation_runs);
  if (!than || s.risk_test_runs != than->risk_test_runs) o << fmt::format("risk_test_runs = {}\n", s.risk_test_runs);
  if (!than || s.risk_healthy_success != than->risk_healthy_success) o << fmt::format("risk_healthy_success = {}\n", s.risk_healthy_success);
  if (!than || s.risk_bisections != than->risk_bisections) o << fmt::format("risk_bisections = {}\n", s.risk_bisections);
  if (!than || s.risk_retrain_iterations != than->risk_retrain_iterations) {
    o << fmt::format("risk_retrain_iterations = {}\n", s.risk_retrain_iterations);
  }
}

}  // namespace

std::string scenarios_toml(const std::vector<Scenario>& scenarios, const std::string& shape, const std::string& comment) {
  if (scenarios.empty()) throw InputError("scenarios", "nothing to write");
  const Scenario& d = scenarios.front();
  std::ostringstream o;
  o.precision(17);
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) o << "# " << line << "\n";
  auto point = [](const Eigen::Vector3d& p) { return fmt::format("[{:.3f}, {:.3f}, {:.3f}]", p.x(), p.y(), p.z()); };
  if (!shape.empty()) o << "shape = \"" << shape << "\"\n";
  o << "\n[defaults]\n"
    << fmt::format("t_max_hours = {}\nhorizon_hours = {}\ngamma = {}\nheadings = {}\nspeeds = {}\n", d.t_max_s / 3600.0,
                   d.horizon_s / 3600.0, d.gamma, d.headings, d.speeds);
  if (d.min_speed_m_s > 0.0) o << fmt::format("min_speed_m_s = {}\n", d.min_speed_m_s);
  o << fmt::format("min_speed_fraction = {}\n", d.min_speed_fraction) << "features = \"" << d.features << "\"\n";
  if (!d.ridge_candidates.empty()) {
    o << "ridge_candidates = [";
    for (std::size_t k = 0; k < d.ridge_candidates.size(); ++k) o << (k ? ", " : "") << d.ridge_candidates[k];
    o << "]\n";
  }
  o << fmt::format("plain_candidate = {}\nplain_ridge = {}\ntime_model = \"{}\"\ntime_rollouts = {}\ntime_ridge = {}\ntime_ridges = [", d.plain_candidate,
                   d.plain_ridge, d.time_model, d.time_rollouts, d.time_ridge);
  for (std::size_t k = 0; k < d.time_ridges.size(); ++k) o << (k ? ", " : "") << d.time_ridges[k];
  o << "]\ntime_correction_bandwidths = [";
  for (std::size_t k = 0; k < d.time_correction_bandwidths.size(); ++k) o << (k ? ", " : "") << d.time_correction_bandwidths[k];
  o << "]\ntime_correction_shrinkages = [";
  for (std::size_t k = 0; k < d.time_correction_shrinkages.size(); ++k) o << (k ? ", " : "") << d.time_correction_shrinkages[k];
  o << "]\n";
  o << fmt::format("selection_transitions = {}\nselection_plateau = {}\n", d.selection_transitions, d.selection_plateau);
  o << fmt::format("lspi_candidate = {}\nlspi_ridge = {}\nlspi_iterations = {}\nlspi_tolerance = {}\n", d.lspi_candidate, d.lspi_ridge,
                   d.lspi_iterations, d.lspi_tolerance);
  o << fmt::format("kernel_candidate = {}\nkernel_features = [", d.kernel_candidate);
  for (std::size_t k = 0; k < d.kernel_features.size(); ++k) o << (k ? ", " : "") << '"' << d.kernel_features[k] << '"';
  o << fmt::format("]\nkernel_ridge = {}\n", d.kernel_ridge);
  // The risk search's settings (docs/learning.md "Risk"), so that train's advice — larger
  // hazard_penalties, more risk_validation_runs — can be followed in this file.
  o << fmt::format("max_hazard = {}\n", d.max_hazard);
  write_risk_settings(o, d, nullptr);
  if (!d.feature_candidates.empty()) {
    o << "feature_candidates = [\n";
    for (const auto& c : d.feature_candidates) o << "  \"" << c << "\",\n";
    o << "]\n";
  }
  o << "\n[defaults.fqi]\n"
    << fmt::format("max_iterations = {}\ntolerance = {}\nridge = {}\nholdout = {}\ninit = \"{}\"\nstandardize = {}\npooled_shrinkage = {}\n"
                   "pooled_ridge = {}\ncross_fit = {}\naverage_last = {}\n",
                   d.fqi.max_iterations, d.fqi.tolerance, d.fqi.ridge, d.fqi.holdout_fraction, d.fqi.goal_radial_init ? "goal-radial" : "zero",
                   d.fqi.standardize, d.fqi.pooled_shrinkage, d.fqi.pooled_ridge, d.fqi.cross_fit, d.fqi.average_last);
  for (const Scenario& s : scenarios) {
    o << "\n[scenarios." << s.name << "]\n";
    if (!s.description.empty()) o << "description = \"" << s.description << "\"\n";
    o << "start_m = " << point(s.start) << "\n";
    auto balls = [&](const char* key, const std::vector<surface_features::Site>& sites) {
      if (sites.empty()) return;
      o << key << " = [";
      for (std::size_t k = 0; k < sites.size(); ++k) {
        o << (k ? ", " : "") << "{ centre_m = " << point(sites[k].centre) << ", radius_m = " << fmt::format("{:.3f}", sites[k].radius_m) << " }";
      }
      o << "]\n";
    };
    balls("goals", s.goals);
    balls("hazards", s.hazards);
    if (s.fqi.ridge != d.fqi.ridge) o << "fqi = { ridge = " << s.fqi.ridge << " }\n";
    if (s.max_hazard != d.max_hazard) o << "max_hazard = " << s.max_hazard << "\n";
    write_risk_settings(o, s, &d);
    if (s.features != d.features) o << "features = \"" << s.features << "\"\n";
    if (s.feature_candidates != d.feature_candidates) {
      o << "feature_candidates = [";
      for (std::size_t k = 0; k < s.feature_candidates.size(); ++k) o << (k ? ", " : "") << "\"" << s.feature_candidates[k] << "\"";
      o << "]\n";
    }
  }
  return o.str();
}

}  // namespace hopnav::rl
