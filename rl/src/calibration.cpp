#include "hopnav/rl/calibration.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/mesh/tri_mesh.hpp"
#include "hopnav/rl/evaluate.hpp"
#include "hopnav/rl/fqi.hpp"
#include "hopnav/rl/policy.hpp"
#include "hopnav/rl/transitions.hpp"

namespace hopnav::rl {
namespace {

/// Streams of the calibration's own: the facet draws, and each facet's rollouts (XORed into the seed).
constexpr std::uint64_t kCalibrationFacets = 0xca11'b7a7'e0f0'0001ULL;
constexpr std::uint64_t kCalibrationRuns = 0xca11'b7a7'e0f0'0002ULL;
constexpr std::uint64_t kTimeModelFacets = 0x7133'30de'1f0f'0003ULL;
constexpr std::uint64_t kTimeModelRuns = 0x7133'30de'1f0f'0004ULL;

/// Up to `count` facets drawn by area (100 tries each) whose nearest rest point lies outside the
/// goals and hazards, and those rest points.
void draw_starts(const dynamics::HopSimulator& sim, const Scenario& scenario, const mesh::TriMesh& mesh, int count, std::uint64_t seed,
                 std::vector<int>& facets, std::vector<dynamics::RestPoint>& starts) {
  const Eigen::Index faces = mesh.num_faces();
  Eigen::VectorXd cumulative(faces);
  double total = 0.0;
  for (Eigen::Index f = 0; f < faces; ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)), c = mesh.vertices.row(mesh.faces(f, 2));
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative(f) = total;
  }
  core::Rng rng(seed, 0);
  for (int draw = 0; static_cast<int>(facets.size()) < count && draw < 100 * count; ++draw) {
    const double u = rng.uniform() * total;
    const auto f = std::min<Eigen::Index>(std::lower_bound(cumulative.data(), cumulative.data() + faces, u) - cumulative.data(), faces - 1);
    const Eigen::Vector3d centroid = mesh::face_centroid(mesh, f);
    const dynamics::RestPoint rest = sim.rest_point_near(centroid);
    if (inside_any(scenario.goals, rest.surface) || inside_any(scenario.hazards, rest.surface)) continue;
    facets.push_back(static_cast<int>(f));
    starts.push_back(rest);
  }
  if (facets.empty()) throw InputError("calibration", "no facet lies outside the goals and hazards");
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

TimeCalibration calibrate_time_map(const dynamics::HopSimulator& sim, const Scenario& scenario, const PolicyFile& policy,
                                   std::shared_ptr<const surface_features::FeatureMap> features, const mesh::TriMesh& mesh,
                                   const TimeCalibrationOptions& options) {
  if (!features || static_cast<Eigen::Index>(features->size()) != policy.theta.rows() || policy.time_theta.rows() != policy.theta.rows()) {
    throw InputError("calibration", "the feature map does not match the policy's parameters");
  }
  if (options.facets < 1 || options.runs < 2) throw InputError("calibration", "needs at least 1 facet and 2 runs per facet");
  std::vector<int> facets;
  std::vector<dynamics::RestPoint> starts;
  draw_starts(sim, scenario, mesh, options.facets, options.seed ^ kCalibrationFacets, facets, starts);
  const auto n = static_cast<Eigen::Index>(facets.size());
  Points3 points(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) points.row(k) = starts[static_cast<std::size_t>(k)].surface.transpose();
  const Eigen::MatrixXd phi = features->evaluate(points);
  Eigen::VectorXd value;
  Eigen::VectorXi action;
  greedy(phi, policy.theta, value, action);
  TimeCalibration out;
  out.facet = Eigen::Map<const Eigen::VectorXi>(facets.data(), n);
  out.predicted_s = expected_time(phi, policy.time_theta, action, policy.horizon_s, points, policy.time_correction);
  out.measured_s.resize(n);
  out.measured_se_s.resize(n);
  const LearnedPolicy learned(features, policy.theta, policy.grid);
  std::vector<double> relative;
  double abs_error = 0.0, measured_total = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    Scenario from = scenario;
    from.start = points.row(k).transpose();
    EvaluationOptions e;
    e.runs = options.runs;
    e.seed = core::mix64(options.seed ^ kCalibrationRuns ^ static_cast<std::uint64_t>(k));
    const Episodes ep = run_episodes(sim, from, learned, e);
    const Eigen::ArrayXd t = ep.time_s.array().min(scenario.horizon_s);
    const double mean = t.mean();
    out.measured_s(k) = mean;
    out.measured_se_s(k) = std::sqrt((t - mean).square().sum() / static_cast<double>(t.size() - 1) / static_cast<double>(t.size()));
    relative.push_back(std::abs(out.predicted_s(k) - mean) / std::max(mean, 1e-9));
    abs_error += std::abs(out.predicted_s(k) - mean);
    measured_total += mean;
  }
  out.median_relative_error = median(relative);
  out.pooled_relative_error = abs_error / std::max(measured_total, 1e-9);
  return out;
}

namespace {

/// β of the ridge fit y ≈ Xβ with standardized columns and a free intercept (carried by the first
/// constant non-zero column; unused constant columns get 0), Tikhonov weight ridge·n.
Eigen::VectorXd ridge_fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, double ridge) {
  const Eigen::Index n = X.rows(), f = X.cols();
  const Eigen::RowVectorXd mean = X.colwise().mean();
  Eigen::RowVectorXd sd = ((X.rowwise() - mean).array().square().colwise().mean()).sqrt();
  Eigen::Index intercept = -1;
  for (Eigen::Index j = 0; j < f; ++j) {
    if (!(sd(j) > 1e-12 * std::max(1.0, std::abs(mean(j))))) {
      if (intercept < 0 && mean(j) != 0.0) intercept = j;
      sd(j) = 0.0;
    }
  }
  if (intercept < 0) throw InputError("time model", "the feature map has no constant feature to carry the intercept");
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(n, f);
  for (Eigen::Index j = 0; j < f; ++j) {
    if (sd(j) > 0.0) Z.col(j) = (X.col(j).array() - mean(j)) / sd(j);
  }
  Eigen::MatrixXd G = Z.transpose() * Z;
  for (Eigen::Index j = 0; j < f; ++j) G(j, j) += sd(j) > 0.0 ? ridge * static_cast<double>(n) : 1.0;  // unused columns pinned to 0
  const double y_mean = y.mean();
  const Eigen::VectorXd w = G.ldlt().solve(Z.transpose() * (y.array() - y_mean).matrix());
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(f);
  double offset = y_mean;
  for (Eigen::Index j = 0; j < f; ++j) {
    if (sd(j) > 0.0) {
      beta(j) = w(j) / sd(j);
      offset -= mean(j) * beta(j);
    }
  }
  beta(intercept) = offset / mean(intercept);
  return beta;
}


}  // namespace

TimeModel time_model_from_rollouts(const dynamics::HopSimulator& sim, const Scenario& scenario,
                                   std::shared_ptr<const surface_features::FeatureMap> features, const Eigen::MatrixXd& theta,
                                   const ActionGrid& grid, const mesh::TriMesh& mesh, const TimeModelOptions& options,
                                   const std::vector<std::pair<std::string, Eigen::MatrixXd>>& alternatives) {
  if (!features || static_cast<Eigen::Index>(features->size()) != theta.rows()) throw InputError("time model", "the features do not match θ");
  if (options.runs < 2 || options.ridges.empty()) throw InputError("time model", "needs runs ≥ 2 and at least one ridge");
  for (const double r : options.ridges) {
    if (!(r >= 0.0)) throw InputError("time model", "ridges must not be negative");
  }
  for (const double b : options.correction_bandwidths) {
    if (!(b > 0.0) || !std::isfinite(b)) throw InputError("time model", "correction bandwidths must be positive");
  }
  for (const double k : options.correction_shrinkages) {
    if (!(k >= 0.0) || !std::isfinite(k)) throw InputError("time model", "correction shrinkages must not be negative");
  }
  std::vector<int> facets;
  std::vector<dynamics::RestPoint> starts;
  draw_starts(sim, scenario, mesh, options.runs, options.seed ^ kTimeModelFacets, facets, starts);
  EvaluationOptions e;
  e.runs = options.runs;
  e.validation = true;
  e.seed = core::mix64(options.seed ^ kTimeModelRuns);
  e.record_states = true;
  e.starts.resize(static_cast<Eigen::Index>(starts.size()), 3);
  for (std::size_t k = 0; k < starts.size(); ++k) e.starts.row(static_cast<Eigen::Index>(k)) = starts[k].surface.transpose();
  const Episodes ep = run_episodes(sim, scenario, LearnedPolicy(features, theta, grid), e);
  const Eigen::MatrixXd X = features->evaluate(ep.states);
  const Eigen::VectorXd y = ep.remaining_s.cwiseMin(scenario.horizon_s);
  Eigen::VectorXd unused;
  Eigen::VectorXi action;
  greedy(X, theta, unused, action);
  // Even episodes fit, odd ones judge (whole episodes: their states are correlated).
  std::vector<Eigen::Index> fit, judge;
  Eigen::Index row = 0;
  for (Eigen::Index r = 0; r < ep.rows(); ++r) {
    for (int k = 0; k < ep.hops(r); ++k, ++row) (r % 2 == 0 ? fit : judge).push_back(row);
  }
  if (row != X.rows()) throw InternalError("time model: recorded states and hop counts differ");
  if (fit.empty() || judge.empty()) throw InputError("time model", "too few recorded states to fit and judge a time model");
  const Eigen::MatrixXd X_fit = X(fit, Eigen::all), X_judge = X(judge, Eigen::all);
  const Eigen::VectorXd y_fit = y(fit), y_judge = y(judge);
  const Eigen::VectorXi a_judge = action(judge);
  // RMS error on single-episode targets: their noise adds the same variance to every candidate's
  // mean square, so the order is that of the model errors.
  auto score = [&](const Eigen::MatrixXd& model) {
    return std::sqrt((expected_time(X_judge, model, a_judge, scenario.horizon_s) - y_judge).squaredNorm() / static_cast<double>(judge.size()));
  };
  auto as_model = [&](const Eigen::VectorXd& beta) {
    Eigen::MatrixXd m(beta.size(), grid.size());
    m.colwise() = beta;
    return m;
  };
  TimeModel out;
  double best = std::numeric_limits<double>::infinity();
  int chosen = -1;
  for (std::size_t k = 0; k < options.ridges.size(); ++k) {
    out.tried.push_back(fmt::format("rollouts ridge {:g}", options.ridges[k]));
    out.holdout_rmse_s.push_back(score(as_model(ridge_fit(X_fit, y_fit, options.ridges[k]))));
    if (out.holdout_rmse_s.back() < best) {
      best = out.holdout_rmse_s.back();
      chosen = static_cast<int>(k);
    }
  }
  for (std::size_t k = 0; k < alternatives.size(); ++k) {
    out.tried.push_back(alternatives[k].first);
    out.holdout_rmse_s.push_back(score(alternatives[k].second));
    if (out.holdout_rmse_s.back() < best) {
      best = out.holdout_rmse_s.back();
      chosen = static_cast<int>(options.ridges.size() + k);
    }
  }
  const bool is_ridge = chosen < static_cast<int>(options.ridges.size());
  const Eigen::MatrixXd model_fit = is_ridge ? as_model(ridge_fit(X_fit, y_fit, options.ridges[static_cast<std::size_t>(chosen)]))
                                             : alternatives[static_cast<std::size_t>(chosen) - options.ridges.size()].second;
  out.name = out.tried[static_cast<std::size_t>(chosen)];
  out.time_theta = is_ridge ? as_model(ridge_fit(X, y, options.ridges[static_cast<std::size_t>(chosen)]))  // refitted on every episode
                            : model_fit;
  // The correction: residuals of the even episodes' model smoothed over the surface, judged on the odd ones.
  const Points3 P_fit = ep.states(fit, Eigen::all), P_judge = ep.states(judge, Eigen::all);
  const Eigen::VectorXd base_judge = expected_time(X_judge, model_fit, a_judge, scenario.horizon_s);
  const Eigen::VectorXd r_fit = y_fit - expected_time(X_fit, model_fit, action(fit), scenario.horizon_s);
  const double radius = mesh::mass_properties(mesh, 1.0).volume_equivalent_radius_m;
  double best_correction = best;  // none
  double bandwidth = 0.0, shrinkage = 0.0;
  const std::string base_name = out.name;
  for (const double b : options.correction_bandwidths) {
    for (const double k : options.correction_shrinkages) {
      const TimeCorrection c = fit_time_correction(P_fit, r_fit, b * radius, k);
      const Eigen::VectorXd t = (base_judge + time_correction_at(c, P_judge)).cwiseMax(0.0).cwiseMin(scenario.horizon_s);
      out.tried.push_back(fmt::format("{} + correction {:g} R x {:g}", base_name, b, k));
      out.holdout_rmse_s.push_back(std::sqrt((t - y_judge).squaredNorm() / static_cast<double>(judge.size())));
      if (out.holdout_rmse_s.back() < best_correction) {
        best_correction = out.holdout_rmse_s.back();
        bandwidth = b * radius;
        shrinkage = k;
        out.name = out.tried.back();
      }
    }
  }
  if (bandwidth > 0.0) {
    const Eigen::VectorXd r = y - expected_time(X, out.time_theta, action, scenario.horizon_s);
    out.correction = fit_time_correction(ep.states, r, bandwidth, shrinkage);
  }
  return out;
}

}  // namespace hopnav::rl
