#include "hopnav/rl/policy.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hopnav/core/error.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/rl/fqi.hpp"

namespace hopnav::rl {

HeuristicHop heuristic_hop(const Eigen::Vector3d& position, const Eigen::Vector3d& normal, const Eigen::Vector3d& gravity,
                           const Eigen::Vector3d& goal, double elevation_deg, double speed_cap) {
  HeuristicHop out;
  const double g = gravity.norm();
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d up = g > 0.0 ? Eigen::Vector3d(-gravity / g) : n;
  const Eigen::Vector3d delta = goal - position;
  Eigen::Vector3d horizontal = delta - delta.dot(up) * up;
  if (horizontal.norm() < 1e-9 * std::max(1.0, delta.norm())) {
    // Goal straight above or below: any vertical plane; take the one holding the normal's lean.
    horizontal = n - n.dot(up) * up;
    if (horizontal.norm() < 1e-12) horizontal = up.unitOrthogonal();
  }
  const double x = horizontal.norm();
  const Eigen::Vector3d u2 = horizontal / x;
  // Directions in the plane: d(β) = cos β · up + sin β · u2; want d·n = cos(elevation).
  const double a = n.dot(up), b = n.dot(u2);
  const double r = std::hypot(a, b), beta0 = std::atan2(b, a);
  const double c = std::cos(elevation_deg * std::numbers::pi / 180.0);
  // When the normal leans far out of the plane no direction of it makes the exact elevation:
  // take the closest (the one nearest the normal's lean toward the goal).
  const double spread = r > 0.0 ? std::acos(std::min(1.0, c / r)) : std::numbers::pi / 2.0;
  const double b1 = beta0 + spread, b2 = beta0 - spread;
  const double beta = std::sin(b1) >= std::sin(b2) ? b1 : b2;
  out.direction = (std::cos(beta) * up + std::sin(beta) * u2).normalized();
  // Planar projectile: elevation above the horizontal θ = π/2 − β, so cos θ = sin β, tan θ = cot β.
  const double cos_t = std::sin(beta), tan_t = std::cos(beta) / std::sin(beta);
  const double y = delta.dot(up);
  const double lift = x * tan_t - y;
  if (cos_t > 1e-9 && lift > 0.0 && g > 0.0) {
    const double v = std::sqrt(g * x * x / (2.0 * cos_t * cos_t * lift));
    out.reachable = v <= speed_cap;
    out.speed_m_s = std::min(v, speed_cap);
  } else {
    out.speed_m_s = speed_cap;
  }
  return out;
}

HeuristicPolicy::HeuristicPolicy(std::shared_ptr<const dynamics::HopSimulator> sim, std::vector<Eigen::Vector3d> goals,
                                 const HeuristicOptions& options)
    : sim_(std::move(sim)), goals_(std::move(goals)), options_(options) {
  if (!sim_) throw Error("HeuristicPolicy: no simulator");
  if (goals_.empty()) throw InputError("heuristic", "needs a goal");
  if (!(options_.v_max_m_s > 0.0) || !std::isfinite(options_.v_max_m_s)) throw InputError("heuristic", "v_max must be positive");
}

HopCommand HeuristicPolicy::act(const dynamics::RestPoint& rest, core::Rng& /*rng*/) const {
  const Eigen::Vector3d& p = rest.position;
  const Eigen::Vector3d* goal = &goals_.front();
  for (const Eigen::Vector3d& q : goals_) {
    if ((q - p).squaredNorm() < (*goal - p).squaredNorm()) goal = &q;
  }
  double u = 0.0;
  Eigen::Vector3d g;
  sim_->field().potential_acceleration(p, u, g);
  const dynamics::Rotation& rot = sim_->rotation();
  const Eigen::Vector3d g_eff = g - rot.omega.cross(rot.omega.cross(p));
  const HeuristicHop h = heuristic_hop(p, rest.normal, g_eff, *goal, sim_->options().elevation_deg, options_.v_max_m_s);
  const dynamics::LaunchFrame frame = sim_->launch_frame(rest);
  const Eigen::Vector3d t = h.direction - h.direction.dot(frame.normal) * frame.normal;
  HopCommand cmd;
  cmd.psi_deg = std::atan2(t.dot(frame.e2), t.dot(frame.e1)) * 180.0 / std::numbers::pi;
  if (cmd.psi_deg < 0.0) cmd.psi_deg += 360.0;
  cmd.speed_m_s = h.speed_m_s;
  if (options_.cap_at_escape) {
    // The noise-free hop at the planned speed plus the noise margin must come back down; if it
    // does not, bisect for the largest speed that does. Deterministic: a fixed stream.
    const double margin = 1.0 + options_.margin_sigma * sim_->options().sigma_speed_rel;
    auto safe = [&](double v) {
      const dynamics::HopResult r = sim_->fly(rest, sim_->launch_velocity(rest, cmd.psi_deg, sim_->options().elevation_deg, v * margin), 0, 0);
      return r.outcome != dynamics::HopOutcome::escaped && r.outcome != dynamics::HopOutcome::timeout;
    };
    if (!safe(cmd.speed_m_s)) {
      double lo = 0.0, hi = cmd.speed_m_s;
      for (int k = 0; k < options_.bisection_steps; ++k) {
        const double mid = 0.5 * (lo + hi);
        (safe(mid) ? lo : hi) = mid;
      }
      cmd.speed_m_s = lo;
    }
  }
  return cmd;
}

HopCommand RandomPolicy::act(const dynamics::RestPoint& /*rest*/, core::Rng& rng) const {
  return grid_command(grid_, static_cast<int>(rng.below(static_cast<std::uint64_t>(grid_.size()))));
}

LearnedPolicy::LearnedPolicy(std::shared_ptr<const surface_features::FeatureMap> features, Eigen::MatrixXd theta, const ActionGrid& grid)
    : features_(std::move(features)), theta_(std::move(theta)), grid_(grid) {
  if (!features_) throw Error("LearnedPolicy: no feature map");
  if (theta_.rows() != features_->size() || theta_.cols() != grid_.size()) {
    throw InputError("policy", "parameters do not match the feature map and action grid");
  }
}

HopCommand LearnedPolicy::act(const dynamics::RestPoint& rest, core::Rng& /*rng*/) const {
  Points3 s(1, 3);
  s.row(0) = rest.surface.transpose();
  Eigen::Index a = 0;
  q_values(s).row(0).maxCoeff(&a);
  return grid_command(grid_, static_cast<int>(a));
}

HopCommand grid_command(const ActionGrid& grid, int action) {
  HopCommand cmd;
  cmd.action = action;
  cmd.psi_deg = grid.psi_deg(action);
  cmd.speed_m_s = grid.speed_m_s(action);
  return cmd;
}

Eigen::VectorXd expected_time(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& time_theta, const Eigen::VectorXi& action, double horizon_s) {
  if (phi.cols() != time_theta.rows() || action.size() != phi.rows()) throw InputError("policy", "the time model does not match the features");
  Eigen::VectorXd t(phi.rows());
  for (Eigen::Index i = 0; i < phi.rows(); ++i) t(i) = std::clamp(phi.row(i).dot(time_theta.col(action(i))), 0.0, horizon_s);
  return t;
}

Eigen::VectorXd expected_time(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& time_theta, const Eigen::VectorXi& action, double horizon_s,
                              const Points3& points, const TimeCorrection& correction) {
  if (points.rows() != phi.rows()) throw InputError("policy", "the time model's points do not match the features");
  // The correction was fitted to the residuals of the clamped model, so it is added after that clamp.
  Eigen::VectorXd t = expected_time(phi, time_theta, action, horizon_s);
  if (!correction.empty()) t += time_correction_at(correction, points);
  return t.cwiseMax(0.0).cwiseMin(horizon_s);
}

FacetTable facet_table(const surface_features::FeatureMap& features, const Eigen::MatrixXd& theta, const Eigen::MatrixXd& time_theta,
                       const TimeCorrection& correction, double horizon_s, const mesh::TriMesh& mesh) {
  Points3 centroids(mesh.faces.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    centroids.row(f) = mesh::face_centroid(mesh, f).transpose();
  }
  FacetTable t;
  const Eigen::MatrixXd phi = features.evaluate(centroids);
  greedy(phi, theta, t.value, t.best_action);
  t.time_s = expected_time(phi, time_theta, t.best_action, horizon_s, centroids, correction);
  return t;
}

}  // namespace hopnav::rl
