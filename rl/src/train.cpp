#include "hopnav/rl/train.hpp"

#include <limits>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/tri_mesh.hpp"
#include <fmt/format.h>

#include "hopnav/surface_features/body.hpp"
#include "hopnav/rl/transitions.hpp"

namespace hopnav::rl {
namespace {

double mean_radius(const mesh::TriMesh& m) {
  const Eigen::RowVector3d c = m.vertices.colwise().mean();
  return (m.vertices.rowwise() - c).rowwise().norm().mean();
}

/// Iterations whose θ the policy file keeps (the reference work's Fig. 5 shows 0, 1, 5, 15).
constexpr int kSnapshotIterations[] = {1, 5, 15, 50};

struct Trained {
  FeatureCandidate candidate;
  FqiResult fqi;
  std::vector<double> start_value;
  std::vector<int> snapshot_iterations;
  std::vector<Eigen::MatrixXd> snapshots;
  std::vector<std::string> names;
  FacetTable table;  ///< made while the feature map exists (building it again would redo the geodesics)
};

Trained train_one(const std::string& spec, const std::shared_ptr<const surface_features::Body>& body, const Transitions& t,
                  const Scenario& scenario, int actions, const TrainProgress& progress) {
  const surface_features::SurfaceData& data = body->data();
  const surface_features::FeatureMap fm(spec, body, scenario.sites());
  FqiData d;
  d.phi = fm.evaluate(t.start);
  d.phi_next = fm.evaluate(t.next);
  d.action = t.action;
  d.reward = t.reward;
  d.terminal = (t.event.array() != 0).cast<std::uint8_t>();
  d.actions = actions;
  d.gamma = scenario.gamma;
  if (scenario.fqi.goal_radial_init) d.initial_value = goal_radial_value(t.start, scenario, 0.25 * mean_radius(data.mesh));
  Points3 start(1, 3);
  start.row(0) = scenario.start.transpose();
  const Eigen::MatrixXd phi_start = fm.evaluate(start);
  Trained out;
  auto callback = [&](const FqiIteration& it, const Eigen::MatrixXd& theta) {
    Eigen::VectorXd v;
    Eigen::VectorXi a;
    greedy(phi_start, theta, v, a);
    out.start_value.push_back(v(0));
    for (const int k : kSnapshotIterations) {
      if (it.iteration == k) {
        out.snapshot_iterations.push_back(k);
        out.snapshots.push_back(theta);
      }
    }
    if (progress) progress(spec, it);
    return true;
  };
  out.fqi = fitted_q_iteration(std::move(d), scenario.fqi, callback);
  // The final value too, so a convergence figure always ends where the fit did.
  if (!out.fqi.history.empty() && (out.snapshot_iterations.empty() || out.snapshot_iterations.back() != out.fqi.history.back().iteration)) {
    out.snapshot_iterations.push_back(out.fqi.history.back().iteration);
    out.snapshots.push_back(out.fqi.theta);
  }
  out.snapshot_iterations.insert(out.snapshot_iterations.begin(), 0);
  out.snapshots.insert(out.snapshots.begin(), out.fqi.initial_theta);
  out.names = fm.names();
  out.table = facet_table(fm, out.fqi.theta, data.mesh);
  out.candidate.spec = spec;
  out.candidate.features = static_cast<int>(fm.size());
  out.candidate.iterations = static_cast<int>(out.fqi.history.size());
  out.candidate.train_residual = out.fqi.history.back().train_residual;
  out.candidate.holdout_residual = out.fqi.history.back().holdout_residual;
  return out;
}

/// What can be checked before the samples are read: they (`source`) were made on the body, with
/// its physics and the scenario's action grid.
void check_samples_for(const surface_features::Body& body, const SampleFileInfo& info, const Scenario& scenario, const std::string& source) {
  const std::string where = body.path().empty() ? std::string("this body") : body.path().string();
  if (info.body_digest != mesh::mesh_digest(body.mesh())) {
    throw InputError(source, "was simulated on another body than " + where + " (mesh digests differ)");
  }
  const std::string physics = surface_features::body_physics(body.parameters());
  if (!info.body_physics.empty() && info.body_physics != physics) {
    throw InputError(source, "was simulated with " + info.body_physics + "; " + where + " has " + physics);
  }
  if (info.grid.headings != scenario.headings || info.grid.speeds != scenario.speeds) {
    throw InputError(scenario.file, "scenario '" + scenario.name + "' asks for " + std::to_string(scenario.headings) + " x " +
                                        std::to_string(scenario.speeds) + " actions, the samples have " + std::to_string(info.grid.headings) +
                                        " x " + std::to_string(info.grid.speeds));
  }
}

/// train_policy after check_samples_for and the samples' own validation.
PolicyFile train_checked(const std::shared_ptr<const surface_features::Body>& body, const HopSamples& samples, const SampleFileInfo& info,
                         const Scenario& scenario, const std::string& source, const TrainOptions& options, const TrainProgress& progress) {
  std::vector<std::string> candidates = options.feature_specs;
  if (candidates.empty()) candidates = scenario.feature_candidates;
  if (candidates.empty()) candidates.push_back(scenario.features);
  // The learned grid: the samples' grid without the speeds below the scenario's minimum.
  int slowest = 0;
  while (slowest < info.grid.speeds && info.grid.speed_m_s(slowest * info.grid.headings) < scenario.min_speed_m_s * (1.0 - 1e-12)) ++slowest;
  if (slowest == info.grid.speeds) throw InputError(scenario.file, "min_speed_m_s leaves no speed of the action grid");
  ActionGrid grid = info.grid;
  grid.speeds = info.grid.speeds - slowest;
  grid.v_min_m_s = info.grid.speed_m_s(slowest * info.grid.headings);
  if (grid.speeds == 1) grid.v_min_m_s = grid.v_max_m_s;
  Transitions t = label_transitions(samples, scenario);
  if (slowest > 0) {
    std::vector<Eigen::Index> keep;
    for (Eigen::Index i = 0; i < t.rows(); ++i) {
      if (t.action(i) >= slowest * info.grid.headings) keep.push_back(i);
    }
    t = select_rows(t, keep);
    t.action.array() -= slowest * info.grid.headings;
  }
  if (t.rows() == 0) throw InputError(source, "no sample starts outside the goals and hazards");
  PolicyFile p;
  double best = std::numeric_limits<double>::infinity();
  for (const std::string& spec : candidates) {
    Trained r;
    try {
      r = train_one(spec, body, t, scenario, grid.size(), progress);
    } catch (const InputError& e) {
      if (e.source() != "features") throw;
      throw InputError(scenario.file, "scenario '" + scenario.name + "': features '" + spec + "': " + e.problem());
    }
    p.candidates.push_back(r.candidate);
    // NaN (no held-out rows) never wins over a number; the first candidate is kept then.
    const double score = std::isnan(r.candidate.holdout_residual) ? r.candidate.train_residual : r.candidate.holdout_residual;
    if (score < best || p.theta.size() == 0) {
      best = score;
      p.features = spec;
      p.feature_names = r.names;
      p.theta = r.fqi.theta;
      p.history = r.fqi.history;
      p.start_value = r.start_value;
      p.converged = r.fqi.converged;
      p.snapshot_iterations = r.snapshot_iterations;
      p.snapshots = r.snapshots;
      p.table = std::move(r.table);
    }
  }
  p.scenario = scenario.name;
  p.scenario_file = scenario.file;
  p.body_digest = info.body_digest;
  p.sample_seed = info.seed;
  p.transitions = t.rows();
  p.grid = grid;
  p.gamma = scenario.gamma;
  p.t_max_s = scenario.t_max_s;
  p.fqi = scenario.fqi;
  p.sites = scenario.sites();
  p.body_physics = surface_features::body_physics(body->parameters());
  p.hop_physics = info.hop_physics;
  return p;
}

}  // namespace

PolicyFile train_policy(const std::shared_ptr<const surface_features::Body>& body, const std::filesystem::path& samples_file,
                        const Scenario& scenario, const TrainOptions& options, const TrainProgress& progress) {
  if (!body) throw Error("train_policy: no body");
  const std::string name = samples_file.string();
  check_scenario_body(scenario, body->parameters().source_file);  // before the sample file is opened
  const SampleFileInfo info = read_sample_info(samples_file);
  check_samples_for(*body, info, scenario, name);
  const HopSamples samples = read_samples(samples_file);
  validate_samples(samples, info.grid, name);
  if (options.status) {
    options.status(fmt::format("{}: {} samples (seed {}), {} x {} actions, {:.4f}-{:.4f} m/s", name, samples.rows(), info.seed,
                               info.grid.headings, info.grid.speeds, info.grid.v_min_m_s, info.grid.v_max_m_s));
  }
  PolicyFile p = train_checked(body, samples, info, scenario, name, options, progress);
  p.samples_file = name;
  return p;
}

}  // namespace hopnav::rl
