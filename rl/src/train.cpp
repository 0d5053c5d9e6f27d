#include "hopnav/rl/train.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <optional>

#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/mesh/tri_mesh.hpp"
#include <fmt/format.h>

#include "hopnav/surface_features/body.hpp"
#include "hopnav/rl/calibration.hpp"
#include "hopnav/rl/evaluate.hpp"
#include "hopnav/rl/reachability.hpp"
#include "hopnav/rl/risk.hpp"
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
  FqiOptions fqi_options;
  std::size_t entry = 0;  // its record's place in PolicyFile::candidates
  // The plateau check's pooled success of its three fits' validation runs (NaN: not checked).
  double plateau_success = std::numeric_limits<double>::quiet_NaN();
};

bool is_plain(const FqiOptions& o) { return std::string(learner_name(o)) == "plain"; }

/// A feature map and the transitions' features on it, shared by every ridge of one spec.
struct Featured {
  std::shared_ptr<const surface_features::FeatureMap> map;
  FqiData data;
  Eigen::MatrixXd phi_start;
};

/// The transitions' features on `map` (its feature map is shared by every candidate on it).
Featured featurize(const std::shared_ptr<const surface_features::FeatureMap>& map, const surface_features::SurfaceData& data, const Transitions& t,
                   const Scenario& scenario, int actions) {
  Featured f;
  f.map = map;
  FqiData& d = f.data;
  d.phi = f.map->evaluate(t.start);
  d.phi_next = f.map->evaluate(t.next);
  d.action = t.action;
  d.reward = t.reward;
  d.terminal = (t.event.array() != 0).cast<std::uint8_t>();
  d.scale_group = f.map->scale_groups();
  d.actions = actions;
  d.gamma = scenario.gamma;
  // The lowest return an episode can earn: a hazard or escape after the whole horizon of hops.
  d.value_min = -(std::max(1.0, scenario.hazard_penalty) + scenario.horizon_s / scenario.t_max_s);
  if (scenario.fqi.goal_radial_init) d.initial_value = goal_radial_value(t.start, scenario, 0.25 * mean_radius(data.mesh));
  Points3 start(1, 3);
  start.row(0) = scenario.start.transpose();
  f.phi_start = f.map->evaluate(start);
  return f;
}

Trained train_one(const Featured& f, const FqiOptions& fqi, const TrainProgress& progress) {
  const std::string& spec = f.map->spec();
  Trained out;
  // V(start) unfloored (max_a Q, which the value floor lets go below 0): a value of −0.3 says
  // more than the 0.000 the displays' max(0, ·) shows.
  auto start_value = [&](const Eigen::MatrixXd& theta) { return (f.phi_start.row(0) * theta).maxCoeff(); };
  auto callback = [&](const FqiIteration& it, const Eigen::MatrixXd& theta) {
    out.start_value.push_back(start_value(theta));
    for (const int k : kSnapshotIterations) {
      if (it.iteration == k) {
        out.snapshot_iterations.push_back(k);
        out.snapshots.push_back(theta);
      }
    }
    if (progress) progress(spec, it);
    return true;
  };
  out.fqi = fqi.method == FqiOptions::Method::lspi ? least_squares_policy_iteration(f.data, fqi, callback)
                                                   : fitted_q_iteration(f.data, fqi, callback);
  // The final value too, so a convergence figure always ends where the fit did.
  if (!out.fqi.history.empty() && (out.snapshot_iterations.empty() || out.snapshot_iterations.back() != out.fqi.history.back().iteration ||
                                   out.fqi.averaged)) {
    out.snapshot_iterations.push_back(out.fqi.history.back().iteration);
    out.snapshots.push_back(out.fqi.theta);
  }
  out.snapshot_iterations.insert(out.snapshot_iterations.begin(), 0);
  out.snapshots.insert(out.snapshots.begin(), out.fqi.initial_theta);
  out.names = f.map->names();
  out.candidate.spec = spec;
  out.candidate.learner = learner_name(fqi);
  out.candidate.ridge = fqi.ridge;
  out.fqi_options = fqi;
  out.candidate.features = static_cast<int>(f.map->size());
  out.candidate.iterations = static_cast<int>(out.fqi.history.size());
  out.candidate.train_residual = out.fqi.history.back().train_residual;
  out.candidate.holdout_residual = out.fqi.history.back().holdout_residual;
  out.candidate.start_value = start_value(out.fqi.theta);
  return out;
}

/// Appends the episodes of `more` (their ends; no recorded states) to `all`.
void append(Episodes& all, const Episodes& more) {
  const Eigen::Index n0 = all.rows(), n1 = more.rows();
  all.event.conservativeResize(n0 + n1);
  all.time_s.conservativeResize(n0 + n1);
  all.hops.conservativeResize(n0 + n1);
  all.event.tail(n1) = more.event;
  all.time_s.tail(n1) = more.time_s;
  all.hops.tail(n1) = more.hops;
}

/// Flies the candidate's greedy policy for validation (TrainOptions::validation_runs).
void validate(FeatureCandidate& c, const Featured& f, const Eigen::MatrixXd& theta, const ActionGrid& grid, const dynamics::HopSimulator& sim,
              const Scenario& scenario, const TrainOptions& options) {
  const LearnedPolicy policy(f.map, theta, grid);
  EvaluationOptions e;
  e.validation = true;
  e.seed = options.validation_seed;
  e.runs = (options.validation_runs + 1) / 2;
  const Episodes at_start = run_episodes(sim, scenario, policy, e);
  e.runs = options.validation_runs - e.runs;
  e.start_radius_m = 3.0 * scenario.goals.front().radius_m;
  Episodes all = at_start;
  if (e.runs > 0) append(all, run_episodes(sim, scenario, policy, e));
  const EvaluationSummary s = summarize(all);
  c.validation_runs = s.runs;
  c.validation_success = s.success.value;
  c.validation_success_lo = s.success.lo;
  c.validation_mean_time_h = s.mean_time_h.value;
}

/// The screening's row order (successive halving; Scenario::selection_transitions).
constexpr std::uint64_t kScreeningRows = 0x5c2e'e41e'0000'0002ULL;

/// The risk search's validation stream (its own: not the selection's, never evaluate's), and the
/// confirmation's (RiskCandidate::confirm_runs), independent of both.
constexpr std::uint64_t kRiskValidation = 0x5a4f'e7c1'0000'0001ULL;
constexpr std::uint64_t kRiskConfirmation = 0x5a4f'e7c1'0000'0002ULL;

/// The candidate's hazard figures from the scenario start (Scenario::risk_validation_runs runs;
/// every λ on the same streams, so their differences are not noise of the draws). Flown in
/// chunks, and stopped once the hazards already seen exceed max_hazards (the most whose bound
/// meets the risk bound at the full count: most_hazards) whatever the rest would do, or (since 0.16) once the
/// successes so far and every run left could no longer reach min_success of the full count (the
/// fraction at which a candidate arrives; 0: never): such a candidate is never kept while another
/// meets the bound and arrives, and its figures are those of the runs flown. Why the second stop:
/// a candidate that stops approaching the goal flies every run to the horizon, the dearest runs
/// of the search (Itokawa `risk`, dataset seed 3: five such candidates flown in full made the
/// train 462 s). `flown`, if given, holds the runs of this stream already flown (a validation
/// stopped before, resumed: the same runs, so the same figures as one flight) and receives all
/// that are flown.
RiskCandidate validate_risk(const Featured& f, const Eigen::MatrixXd& theta, const ActionGrid& grid, const dynamics::HopSimulator& sim,
                            const Scenario& scenario, const TrainOptions& options, double penalty, Eigen::Index max_hazards,
                            std::uint64_t stream, double min_success = 0.0, Episodes* flown = nullptr) {
  EvaluationOptions e;
  e.validation = true;
  e.seed = core::mix64(options.validation_seed ^ stream);
  const int total = scenario.risk_validation_runs, chunk = std::max(50, (total + 7) / 8);
  const LearnedPolicy policy(f.map, theta, grid);
  Episodes ep;
  if (flown) ep = *flown;
  Eigen::Index hazards = (ep.event.array() == static_cast<std::uint8_t>(HopEvent::hazard)).count();
  Eigen::Index goals = (ep.event.array() == static_cast<std::uint8_t>(HopEvent::goal)).count();
  while (ep.rows() < total) {
    e.first_run = static_cast<int>(ep.rows());
    e.runs = std::min(chunk, total - e.first_run);
    const Episodes part = run_episodes(sim, scenario, policy, e);
    append(ep, part);
    hazards += (part.event.array() == static_cast<std::uint8_t>(HopEvent::hazard)).count();
    goals += (part.event.array() == static_cast<std::uint8_t>(HopEvent::goal)).count();
    if (hazards > max_hazards) break;
    if (static_cast<double>(goals + (total - ep.rows())) < min_success * total) break;
  }
  if (flown) *flown = ep;
  const EvaluationSummary s = summarize(ep);
  const RiskSummary r = summarize_risk(ep, s, scenario.horizon_s, 0.1);
  RiskCandidate c;
  c.hazard_penalty = penalty;
  c.runs = static_cast<int>(ep.rows());
  c.hazard = r.hazard;
  c.hazard_hi = r.hazard_hi;
  c.success = s.success.value;
  c.mean_time_h = r.mean_time_h;
  return c;
}

constexpr double kTie = 0.01;  // lower bounds this close are a tie, decided by time

/// The bound a candidate competes with: a plateau-checked one its plateau bound
/// (Scenario::selection_plateau), any other its own.
double selection_bound(const FeatureCandidate& c) { return std::isnan(c.plateau_lo) ? c.validation_success_lo : c.plateau_lo; }

/// Whether candidate a is preferred to b (see train_policy).
bool better(const FeatureCandidate& a, const FeatureCandidate& b) {
  if (a.validation_runs == 0 || b.validation_runs == 0) {
    auto score = [](const FeatureCandidate& c) { return std::isnan(c.holdout_residual) ? c.train_residual : c.holdout_residual; };
    return score(a) < score(b);
  }
  const double lo_a = selection_bound(a), lo_b = selection_bound(b);
  if (std::abs(lo_a - lo_b) > kTie) return lo_a > lo_b;
  const double ta = std::isnan(a.validation_mean_time_h) ? std::numeric_limits<double>::infinity() : a.validation_mean_time_h;
  const double tb = std::isnan(b.validation_mean_time_h) ? std::numeric_limits<double>::infinity() : b.validation_mean_time_h;
  return ta < tb;
}

/// The learners to try (TrainOptions::learners, or the scenario's): the fqi settings and the
/// robust learner at each candidate ridge; plain, LSPI and the kernel averager at their own ridge
/// (at the given ridges when train is given learners and ridges). The kernel averager's come
/// back apart in `kernel`: it learns on its own features.
void learner_settings(const Scenario& scenario, const TrainOptions& options, std::vector<FqiOptions>& linear, std::vector<FqiOptions>& kernel) {
  std::vector<double> ridges = options.ridges;
  if (ridges.empty()) ridges = scenario.ridge_candidates;
  if (ridges.empty()) ridges.push_back(scenario.fqi.ridge);
  std::vector<std::string> kinds = options.learners;
  if (kinds.empty()) {
    kinds.push_back("fqi");
    if (options.ridges.empty() && scenario.plain_candidate && !is_plain(scenario.fqi)) kinds.push_back("plain");
    if (scenario.lspi_candidate) kinds.push_back("lspi");
    if (scenario.kernel_candidate) kinds.push_back("kernel");
  }
  const bool given = !options.learners.empty() && !options.ridges.empty();
  for (const std::string& kind : kinds) {
    FqiOptions o = scenario.fqi;
    std::vector<double> at = ridges;
    auto own_ridge = [&](double r) {
      if (!given) at = {r};
    };
    if (kind == "robust") {
      o.standardize = o.pooled_shrinkage = o.cross_fit = true;
    } else if (kind == "plain") {
      o.standardize = o.pooled_shrinkage = o.cross_fit = false;
      o.average_last = 1;
      own_ridge(scenario.plain_ridge);
    } else if (kind == "lspi") {
      o.method = FqiOptions::Method::lspi;
      o.max_iterations = std::min(scenario.fqi.max_iterations, scenario.lspi_iterations);
      o.tolerance = scenario.lspi_tolerance;
      own_ridge(scenario.lspi_ridge);
    } else if (kind == "kernel") {
      o.method = FqiOptions::Method::averager;
      // Without cross-fitting: the double estimator's argmax-from-one-fold breaks the averager's
      // contraction (measured: not converged after 400 iterations with it).
      o.standardize = o.pooled_shrinkage = o.cross_fit = false;
      own_ridge(scenario.kernel_ridge);
    } else if (kind != "fqi") {
      throw InputError("--learners", "unknown learner '" + kind + "' (expected robust, plain, lspi or kernel)");
    }
    std::vector<FqiOptions>& out = kind == "kernel" ? kernel : linear;
    for (const double ridge : at) {
      out.push_back(o);
      out.back().ridge = ridge;
    }
  }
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
  const double min_speed = scenario.min_speed_m_s > 0.0 ? scenario.min_speed_m_s : scenario.min_speed_fraction * info.grid.v_max_m_s;
  int slowest = 0;
  while (slowest < info.grid.speeds && info.grid.speed_m_s(slowest * info.grid.headings) < min_speed * (1.0 - 1e-12)) ++slowest;
  if (slowest == info.grid.speeds) throw InputError(scenario.file, "min_speed_m_s / min_speed_fraction leaves no speed of the action grid");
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
  std::vector<FqiOptions> learners, kernel_learners;
  learner_settings(scenario, options, learners, kernel_learners);
  const std::vector<std::string>& kernel_specs = options.kernel_specs.empty() ? scenario.kernel_features : options.kernel_specs;
  if (!options.kernel_specs.empty() && kernel_learners.empty()) {
    throw InputError("--kernel-features", "the kernel averager is not among the learners tried (--learners kernel, or kernel_candidate)");
  }
  const auto sim = options.validation_runs > 0 ? body->simulator(dynamics::parse_hop_options(info.hop_physics, source)) : nullptr;
  PolicyFile p;
  std::optional<Trained> best;
  std::shared_ptr<const Featured> best_features;  // the winner's map and features (kept, not copied)
  // Feature maps, built once per spec (the geodesics are their cost); a spec a body does not
  // suit (fewer vertices than kernel centres) gives none and why.
  std::map<std::string, std::shared_ptr<const surface_features::FeatureMap>> maps;
  std::string skipped;  // why the last kernel spec was not tried
  auto map_of = [&](const std::string& spec, bool kernel) -> std::shared_ptr<const surface_features::FeatureMap> {
    if (const auto it = maps.find(spec); it != maps.end()) return it->second;
    try {
      return maps[spec] = std::make_shared<const surface_features::FeatureMap>(spec, body, scenario.sites());
    } catch (const InputError& e) {
      if (e.source() != "features") throw;
      // A body one kernel spec does not suit keeps the other candidates: the other learners, or
      // the averager on another kernel spec.
      if (kernel && ((options.learners.empty() && !learners.empty()) || kernel_specs.size() > 1)) {
        skipped = "features '" + spec + "': " + e.problem();
        if (options.status) options.status("kernel averager not tried: " + skipped);
        return maps[spec] = nullptr;
      }
      throw InputError(scenario.file, "scenario '" + scenario.name + "': features '" + spec + "': " + e.problem());
    }
  };
  // Trains, validates and reports one candidate on `f`; it joins the list with the rows it saw
  // (neighbour_of ≥ 0: as a plateau retrain of that candidate).
  auto try_candidate = [&](const Featured& f, const FqiOptions& fqi, int neighbour_of = -1) {
    Trained r = train_one(f, fqi, progress);
    r.candidate.transitions = f.data.phi.rows();
    r.candidate.neighbour_of = neighbour_of;
    if (sim) validate(r.candidate, f, r.fqi.theta, grid, *sim, scenario, options);
    if (options.status) {
      options.status(fmt::format("{} {} {} ridge {:g}{}: {} iterations{}, V(start) {:.3f}, validation success {:.1f} % (lower bound {:.1f} %), "
                                 "mean time {:.2f} h",
                                 neighbour_of < 0 ? "candidate" : "plateau check:", f.map->spec(), r.candidate.learner, fqi.ridge,
                                 r.candidate.transitions < t.rows() ? fmt::format(" on {} of {} transitions", r.candidate.transitions, t.rows()) : "",
                                 r.candidate.iterations, r.fqi.converged ? "" : " (not converged)", r.candidate.start_value,
                                 100.0 * r.candidate.validation_success, 100.0 * r.candidate.validation_success_lo, r.candidate.validation_mean_time_h));
    }
    r.entry = p.candidates.size();
    p.candidates.push_back(r.candidate);
    return r;
  };
  // The linear candidates: every feature spec with every linear learner.
  std::vector<std::pair<std::string, FqiOptions>> linear;
  for (const std::string& spec : candidates) {
    for (const FqiOptions& o : learners) linear.emplace_back(spec, o);
  }
  // How many candidates the selection compares (before any screening: the plateau check's rule).
  const std::size_t compared = linear.size() + (kernel_learners.empty() ? 0 : kernel_specs.size() * kernel_learners.size());
  // Above selection_transitions they are screened by successive halving (Jamieson & Talwalkar
  // 2016): all on a random 1/2^R of the rows, the better half by validation on twice as many, …,
  // the last one on all of them (R = ⌈log2 candidates⌉): about R + 1 full fits instead of one per
  // candidate. Each round's rows contain the previous round's.
  if (scenario.selection_transitions > 0 && t.rows() > scenario.selection_transitions && linear.size() > 1) {
    int rounds = 0;
    while ((std::size_t{1} << rounds) < linear.size()) ++rounds;
    std::vector<Eigen::Index> order(static_cast<std::size_t>(t.rows()));
    std::iota(order.begin(), order.end(), Eigen::Index{0});
    const std::uint64_t seed = core::mix64(options.validation_seed ^ kScreeningRows);
    std::vector<std::uint64_t> key(order.size());
    for (std::size_t i = 0; i < key.size(); ++i) key[i] = core::mix64(seed ^ static_cast<std::uint64_t>(i));
    std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return key[static_cast<std::size_t>(a)] < key[static_cast<std::size_t>(b)]; });
    for (int round = 0; round < rounds && linear.size() > 1; ++round) {
      std::vector<Eigen::Index> rows(order.begin(), order.begin() + (t.rows() >> (rounds - round)));
      std::sort(rows.begin(), rows.end());
      const Transitions sub = select_rows(t, rows);
      std::vector<std::pair<FeatureCandidate, std::size_t>> scored;
      std::map<std::string, Featured> on_rows;
      for (std::size_t k = 0; k < linear.size(); ++k) {
        const auto& [spec, fqi] = linear[k];
        if (!on_rows.count(spec)) on_rows.emplace(spec, featurize(map_of(spec, false), body->data(), sub, scenario, grid.size()));
        scored.emplace_back(try_candidate(on_rows.at(spec), fqi).candidate, k);
      }
      // The better half, picked one at a time as the final choice is (better() ties within 0.01,
      // which is not an ordering a sort may rely on), kept in their order.
      std::vector<bool> keep(scored.size(), false);
      for (std::size_t n = 0; n < (scored.size() + 1) / 2; ++n) {
        std::optional<std::size_t> pick;
        for (std::size_t k = 0; k < scored.size(); ++k) {
          if (!keep[k] && (!pick || better(scored[k].first, scored[*pick].first))) pick = k;
        }
        keep[*pick] = true;
      }
      std::vector<std::pair<std::string, FqiOptions>> kept;
      for (std::size_t k = 0; k < scored.size(); ++k) {
        if (keep[k]) kept.push_back(linear[scored[k].second]);
      }
      linear = std::move(kept);
    }
  }
  // What to train on all rows: the (remaining) linear candidates, the kernel specs with the averager.
  std::vector<std::pair<std::string, std::vector<FqiOptions>>> plan;
  for (const auto& [spec, fqi] : linear) {
    if (plan.empty() || plan.back().first != spec) plan.emplace_back(spec, std::vector<FqiOptions>());
    plan.back().second.push_back(fqi);
  }
  const std::size_t linear_specs = plan.size();
  if (!kernel_learners.empty()) {
    for (const std::string& spec : kernel_specs) plan.emplace_back(spec, kernel_learners);
  }
  // The plateau check (Scenario::selection_plateau): a candidate about to lead is retrained at
  // ridge ÷ and × the factor on the same rows and validated on the same streams, and competes
  // with its plateau bound: the Wilson lower bound of the three fits' validation runs pooled,
  // or its own where that is lower. Its plateau bound is at most its own, so one that
  // does not lead on its own bound needs no check: the result is the candidate with the best
  // plateau bound, with no more checks than candidates that came to lead. With one candidate
  // there is nothing to choose, so nothing is checked (train --learners L --ridge R: the sweeps).
  // A screened selection compared all of its candidates, though one linear survivor is left.
  const bool check_plateau = sim && scenario.selection_plateau > 1.0 && compared > 1;
  // `index`: r's entry in the list. Returns the retrains it fitted anew (a reused record has no θ
  // here).
  auto plateau = [&](Trained& r, const Featured& f, std::size_t index) {
    std::vector<Trained> fitted;
    // A ridge of 0 (given with --ridges) has no ratio neighbourhood: it competes on its own bound.
    if (!(r.fqi_options.ridge > 0.0)) return fitted;
    auto successes = [](const FeatureCandidate& c) { return static_cast<Eigen::Index>(std::llround(c.validation_success * c.validation_runs)); };
    Eigen::Index k = successes(r.candidate), n = r.candidate.validation_runs;
    for (const double factor : {1.0 / scenario.selection_plateau, scenario.selection_plateau}) {
      FqiOptions o = r.fqi_options;
      o.ridge *= factor;
      // A fit already made (another leader's retrain: 0.01·√10 is 0.1/√10 to rounding) is the
      // same fit on the same rows, validated on the same streams: its record is reused.
      const auto same = std::find_if(p.candidates.begin(), p.candidates.end(), [&](const FeatureCandidate& c) {
        return c.spec == r.candidate.spec && c.learner == r.candidate.learner && c.transitions == r.candidate.transitions &&
               std::abs(c.ridge - o.ridge) <= 1e-9 * o.ridge;
      });
      if (same != p.candidates.end()) {
        FeatureCandidate c = *same;
        c.neighbour_of = static_cast<int>(index);
        c.plateau_lo = std::numeric_limits<double>::quiet_NaN();
        if (options.status) {
          options.status(fmt::format("plateau check: {} {} ridge {:g}: the fit of candidate {} again (not retrained)", c.spec, c.learner,
                                     c.ridge, same - p.candidates.begin()));
        }
        p.candidates.push_back(c);
      } else {
        fitted.push_back(try_candidate(f, o, static_cast<int>(index)));
      }
      const FeatureCandidate& c = p.candidates.back();
      k += successes(c);
      n += c.validation_runs;
    }
    // The pooled bound of the three, never above the candidate's own (so that a candidate not
    // leading on its own bound needs no check): a cliff beside it costs in proportion to its
    // depth, the noise of 200 runs per fit averages out (the lowest of the three bounds, tried
    // first, let a neighbour at 99 % against 100 % decide for a slower candidate).
    const double lo = std::min(r.candidate.validation_success_lo, wilson_interval(k, n).lo);
    r.candidate.plateau_lo = p.candidates[index].plateau_lo = lo;
    r.plateau_success = static_cast<double>(k) / static_cast<double>(n);
    if (options.status) {
      options.status(fmt::format("plateau of {} {} ridge {:g} (x {:.3g}^±1): {} of {} validation runs succeed, plateau bound {:.1f} %", f.map->spec(),
                                 r.candidate.learner, r.fqi_options.ridge, scenario.selection_plateau, k, n, 100.0 * lo));
    }
    return fitted;
  };
  // The walk into a plateau (since 0.14): a retrain (a new fit) whose own lower bound is above
  // the leader's success — the candidate just checked, or the best so far where that is better;
  // for a checked one the three fits' pooled success — is a candidate too: it beats the plateau it
  // came from with 95 % confidence (a lower bound above a lower bound would promote on the noise
  // of 200 runs, the first form tried). It joins the list again (a copy of its record, as a
  // candidate) and is checked in turn — one new fit, its other neighbour is the candidate it came
  // from — and replaces that candidate where it is better on its plateau bound. A cliff beside a
  // good ridge then moves the choice off the edge instead of only marking the edge down. Time alone
  // promotes nothing (on a plateau the walk would only cost fits), and kMaxPromotions caps the
  // fits one candidate's walk may add.
  constexpr int kMaxPromotions = 3;
  auto check = [&](Trained& r, const Featured& f) {
    auto fitted = plateau(r, f, r.entry);
    for (int step = 0; step < kMaxPromotions; ++step) {
      const Trained& leader = best && better(best->candidate, r.candidate) ? *best : r;
      const double bar = std::isnan(leader.plateau_success) ? leader.candidate.validation_success : leader.plateau_success;
      std::optional<std::size_t> pick;
      for (std::size_t k = 0; k < fitted.size(); ++k) {
        const FeatureCandidate& c = fitted[k].candidate;
        if (c.validation_runs > 0 && c.validation_success_lo > bar && (!pick || better(c, fitted[*pick].candidate))) pick = k;
      }
      if (!pick) return;
      Trained q = std::move(fitted[*pick]);
      q.candidate.neighbour_of = -1;
      q.entry = p.candidates.size();
      p.candidates.push_back(q.candidate);
      if (options.status) {
        options.status(fmt::format("plateau check: {} {} ridge {:g}: its lower bound {:.1f} % is above the leader's success ({:.1f} %): a candidate, "
                                   "checked in turn",
                                   q.candidate.spec, q.candidate.learner, q.fqi_options.ridge, 100.0 * q.candidate.validation_success_lo, 100.0 * bar));
      }
      fitted = plateau(q, f, q.entry);
      if (better(q.candidate, r.candidate)) r = std::move(q);
    }
  };
  const double max_hazard = options.max_hazard >= 0.0 ? options.max_hazard : scenario.max_hazard;
  // Under a risk bound, the best candidate of each learner family (0: linear, 1: the averager) and
  // its feature map: the risk search's second base is the other family's (below). Its features are
  // made again only if that search runs (they are the largest matrices a train holds).
  std::optional<Trained> family_best[2];
  std::shared_ptr<const surface_features::FeatureMap> family_map[2];
  int best_family = 0;
  for (std::size_t k = 0; k < plan.size(); ++k) {
    const auto map = map_of(plan[k].first, k >= linear_specs);
    if (!map) continue;
    const int family = k >= linear_specs ? 1 : 0;
    const auto featured = std::make_shared<const Featured>(featurize(map, body->data(), t, scenario, grid.size()));
    for (const FqiOptions& fqi : plan[k].second) {
      Trained r = try_candidate(*featured, fqi);
      if (check_plateau && (!best || better(r.candidate, best->candidate))) check(r, *featured);
      if (max_hazard > 0.0 && (!family_best[family] || better(r.candidate, family_best[family]->candidate))) {
        family_best[family] = r;
        family_map[family] = map;
      }
      if (!best || better(r.candidate, best->candidate)) {
        best = std::move(r);
        best_features = featured;
        best_family = family;
      }
    }
  }
  maps.clear();  // (the winner's map lives on in best_features, the other family's in family_map)
  const std::optional<Trained>& other = family_best[1 - best_family];
  family_best[best_family].reset();  // (a copy of best)
  // A risk bound: a constrained MDP by its Lagrangian. The selected candidate (features, learner,
  // ridge) is retrained with a hazard earning −λ for each λ, and the fastest whose hazard bound
  // holds on validation rollouts is kept (docs/learning.md, "Risk").
  if (!best) throw InputError(scenario.file, "scenario '" + scenario.name + "': no kernel_features spec suits this body (" + skipped + ")");
  p.max_hazard = max_hazard;
  p.hazard_penalty = scenario.hazard_penalty;
  if (max_hazard > 0.0) {
    if (!sim) throw InputError("--max-hazard", "needs validation rollouts (--validation-runs > 0)");
    if (scenario.hazards.empty()) throw InputError(scenario.file, "scenario '" + scenario.name + "' has no hazard to bound");
    std::vector<double> penalties = scenario.hazard_penalties;
    std::sort(penalties.begin(), penalties.end());
    penalties.erase(std::unique(penalties.begin(), penalties.end()), penalties.end());
    // The penalized critic's P_H: FQE of "ends in a hazard or off the body" under the risk-neutral
    // policy (both cost max(1, λ): hop_reward), so Q_R − (λ − 1) P_H is the Lagrangian's Q.
    Eigen::VectorXd in_hazard(t.rows());
    for (Eigen::Index i = 0; i < t.rows(); ++i) {
      const auto e = static_cast<HopEvent>(t.event(i));
      in_hazard(i) = e == HopEvent::hazard || e == HopEvent::escape ? 1.0 : 0.0;
    }
    std::vector<Trained> trained;
    std::vector<std::shared_ptr<const Featured>> made_on;  // each candidate's features (its map flies it)
    std::vector<Episodes> flown;  // each candidate's validation runs (their ends), to resume a stopped one
    // Room for a test (Scenario::risk_test_runs): the most hazards a stream may show, and the two
    // streams pooled (a confirmation flies as many runs as a validation).
    const int total = scenario.risk_validation_runs;
    const double pooled_max = scenario.risk_test_runs > 0 ? demonstrable_rate(max_hazard, scenario.risk_test_runs) : 1.0;
    const Eigen::Index stream_cap = most_hazards(max_hazard, total);
    const Eigen::Index validation_cap = pooled_max < 1.0 ? std::min(stream_cap, most_hazards(pooled_max, 2 * static_cast<Eigen::Index>(total))) : stream_cap;
    p.risk_test_runs = scenario.risk_test_runs;
    p.risk_pooled_max = pooled_max;
    p.risk_retrain_iterations = scenario.risk_retrain_iterations;
    if (options.status && pooled_max < 1.0) {
      options.status(fmt::format("risk: room for a test of {} runs: a candidate keeps the bound {:.2f} % where its validation and confirmation "
                                 "runs pooled bound it by {:.3f} % (at most {} hazards in {} validation runs)",
                                 scenario.risk_test_runs, 100.0 * max_hazard, 100.0 * pooled_max, validation_cap, total));
    }
    // The confirmation of candidate k (RiskCandidate::confirm_runs).
    auto confirm = [&](std::size_t k) {
      RiskCandidate& c = p.risk_candidates[k];
      const Eigen::Index pool_left = pooled_max < 1.0 ? most_hazards(pooled_max, static_cast<Eigen::Index>(c.runs) + total) - hazard_count(c.hazard, c.runs)
                                                      : stream_cap;
      const RiskCandidate again = validate_risk(*made_on[k], trained[k].fqi.theta, grid, *sim, scenario, options, c.hazard_penalty,
                                                std::min(stream_cap, pool_left), kRiskConfirmation);
      c.confirm_runs = again.runs;
      c.confirm_hazard = again.hazard;
      c.confirm_hazard_hi = again.hazard_hi;
      c.confirm_success = again.success;
    };
    // Whether a candidate still arrives: its validation success against the risk-neutral policy's
    // (the first candidate: the selected one, flown in full) on the same runs; one that never
    // reaches the goal never arrives.
    auto arrival_success = [&] { return scenario.risk_healthy_success * p.risk_candidates.front().success; };
    auto arrives = [&](const RiskCandidate& c) { return c.success > 0.0 && c.success >= arrival_success(); };
    // Whether a validation's hazards so far could still meet the bound on its full count (one
    // stopped early for them cannot; one stopped because it could no longer arrive may:
    // validate_risk), and whether a full one meets it (then it may be confirmed).
    auto could_meet = [&](const RiskCandidate& c) { return hazard_count(c.hazard, c.runs) <= validation_cap; };
    auto passes_validation = [&](const RiskCandidate& c) { return c.runs >= total && could_meet(c); };
    auto stopped_because = [&](const RiskCandidate& c) -> const char* {
      if (c.runs >= total) return "";
      return could_meet(c) ? " (stopped: it can no longer arrive)" : " (stopped: the bound cannot be met)";
    };
    auto meets = [&](const RiskCandidate& c) { return meets_hazard_bound(c, max_hazard, pooled_max); };
    auto met_arriving = [&] { return std::any_of(p.risk_candidates.begin(), p.risk_candidates.end(), [&](const RiskCandidate& c) { return meets(c) && arrives(c); }); };
    // The search from one base candidate (its features, learner and ridge): the selected one, then
    // (below) the other family's best. until_met: every sequence after the one that found a
    // candidate keeping the bound while arriving is left out (the second base's search is for a
    // policy that keeps the bound at all; its cost stays within the training budget).
    auto search_from = [&](const Trained& neutral, const std::shared_ptr<const Featured>& base, bool until_met) {
      Featured f = *base;  // one copy: only the rewards change with λ
      // The retrains' learner (Scenario::risk_retrain_iterations): from the base's θ, with at most
      // that many iterations; LSPI, which starts from a policy, from scratch.
      FqiOptions retrain = neutral.fqi_options;
      if (scenario.risk_retrain_iterations > 0 && retrain.method != FqiOptions::Method::lspi) {
        f.data.start_theta = neutral.fqi.theta;
        retrain.max_iterations = std::min(retrain.max_iterations, scenario.risk_retrain_iterations);
      }
      // (The policy records the base's learner options, and the time model fits with them; the
      // warm start is the file's risk_retrain_iterations.)
      auto retrained = [&] {
        Trained x = train_one(f, retrain, progress);
        x.fqi_options = neutral.fqi_options;
        return x;
      };
      const std::string from = risk_base_name(neutral.candidate.spec, neutral.candidate.learner, neutral.fqi_options.ridge);
      const Eigen::MatrixXd hazard_theta = fit_hazard_to_end(base->data, in_hazard, neutral.fqi.theta, neutral.fqi_options);
      // Confirmed during the search: a candidate that meets the bound on validation and arrives (the
      // search stops at one that keeps the bound and arrives). One that does not arrive is confirmed
      // only if no arriving one keeps the bound (below): its runs to the horizon are the dearest.
      auto tried = [&](Trained x, double penalty, const char* method, double margin) {
        // (The selected risk-neutral policy is flown in full: every other candidate's success is
        // measured against its own.)
        const bool first = p.risk_candidates.empty();
        const Eigen::Index max_hazards = first ? static_cast<Eigen::Index>(total) : validation_cap;
        const double min_success = first ? 0.0 : arrival_success();
        trained.push_back(std::move(x));
        made_on.push_back(base);
        flown.emplace_back();
        p.risk_candidates.push_back(validate_risk(f, trained.back().fqi.theta, grid, *sim, scenario, options, penalty, max_hazards,
                                                  kRiskValidation, min_success, &flown.back()));
        RiskCandidate& c = p.risk_candidates.back();
        c.method = method;
        c.margin = margin;
        c.base = from;
        if (passes_validation(c) && arrives(c)) confirm(p.risk_candidates.size() - 1);
        if (options.status) {
          options.status(fmt::format("risk: hazard penalty {:g} ({}{}): hazard {:.2f} % (upper 95 % bound {:.2f} %), success {:.1f} %, mean time to "
                                     "goal {:.2f} h (failures at the horizon), {} validation runs from the start{}{}",
                                     penalty, method, margin > 0.0 ? fmt::format(", hazards grown by {:g} of their radius", margin) : "",
                                     100.0 * c.hazard, 100.0 * c.hazard_hi, 100.0 * c.success, c.mean_time_h, c.runs,
                                     stopped_because(c),
                                     c.confirm_runs == 0 ? ""
                                                         : fmt::format("; confirmation: hazard {:.2f} % (upper 95 % bound {:.2f} %{}), success {:.1f} %, {} runs",
                                                                       100.0 * c.confirm_hazard, 100.0 * c.confirm_hazard_hi,
                                                                       meets(c) ? "" : ": the bound is not confirmed",
                                                                       100.0 * c.confirm_success, c.confirm_runs)));
        }
        return c;  // a copy: the list grows
      };
      // Each method and margin ascends the penalties; a search stops at its first candidate that
      // meets the bound and still arrives (a larger λ only buys safety with time), and after one
      // that no longer arrives — a policy that stops approaching a goal beside a hazard — it
      // bisects (geometrically, risk_bisections times) between that λ and the last that arrived.
      // The base at λ = hazard_penalty first (for the selected one: the reference every other
      // candidate is measured against).
      const RiskCandidate neutral_risk = tried(neutral, scenario.hazard_penalty, "retrain", 0.0);
      // skip_neutral: the sequence's λ = hazard_penalty is the base itself (flown already), the
      // first λ that arrives where it arrives.
      auto search = [&](const std::function<RiskCandidate(double)>& make, bool skip_neutral) {
        if ((skip_neutral && meets(neutral_risk)) || (until_met && met_arriving())) return;
        std::optional<double> last_arrived;
        // (The selected policy is its own reference: as before 0.15, its λ counts as arrived even
        // where it never reaches the goal. A second base's λ only where it arrives.)
        if (skip_neutral && (!until_met || arrives(neutral_risk))) last_arrived = scenario.hazard_penalty;
        std::vector<double> done;  // the λ of this sequence so far
        if (skip_neutral) done.push_back(scenario.hazard_penalty);
        for (const double penalty : penalties) {
          if (skip_neutral && penalty == scenario.hazard_penalty) continue;
          done.push_back(penalty);
          const RiskCandidate c = make(penalty);
          if (arrives(c) && meets(c)) return;
          if (!arrives(c)) {
            double lo = last_arrived.value_or(0.0), hi = penalty;
            for (int b = 0; b < scenario.risk_bisections && last_arrived; ++b) {
              const double mid = std::sqrt(lo * hi);
              if (std::find(done.begin(), done.end(), mid) != done.end()) break;
              done.push_back(mid);
              const RiskCandidate m = make(mid);
              if (arrives(m) && meets(m)) return;
              (arrives(m) ? lo : hi) = mid;
            }
            return;
          }
          last_arrived = penalty;
        }
      };
      // The penalty's rewards and value floor on the given events.
      auto relabel = [&](double penalty, const std::function<HopEvent(Eigen::Index)>& event) {
        Scenario at = scenario;
        at.hazard_penalty = penalty;
        for (Eigen::Index i = 0; i < t.rows(); ++i) f.data.reward(i) = hop_reward(at, event(i), t.time_s(i));
        f.data.value_min = -(std::max(1.0, penalty) + scenario.horizon_s / scenario.t_max_s);
      };
      auto as_labelled = [&](Eigen::Index i) { return static_cast<HopEvent>(t.event(i)); };
      search(
          [&](double penalty) {
            relabel(penalty, as_labelled);
            return tried(retrained(), penalty, "retrain", 0.0);
          },
          true);
      search(
          [&](double penalty) {
            Trained critic = neutral;
            critic.fqi.theta = neutral.fqi.theta - (penalty - scenario.hazard_penalty) * hazard_theta;
            return tried(std::move(critic), penalty, "critic", 0.0);
          },
          true);
      // Constraint tightening: the same retrains on labels with the hazards grown (the rows and
      // their features stay; a hop touching a grown ball becomes a terminal hazard). The data see
      // a 1 % risk per action near the start only through a handful of launches; a grown hazard is
      // hit often enough to be seen, and a policy that keeps clear of it keeps clear of the real one.
      for (const double margin : scenario.hazard_margins) {
        if (!(margin > 0.0)) continue;
        Scenario grown = scenario;
        for (surface_features::Site& h : grown.hazards) h.radius_m *= 1.0 + margin;
        // The grown balls contain the real ones, so an event only ever turns into a hazard.
        std::vector<HopEvent> events(static_cast<std::size_t>(t.rows()));
        for (Eigen::Index i = 0; i < t.rows(); ++i) {
          events[static_cast<std::size_t>(i)] = classify_sample(grown, samples, static_cast<Eigen::Index>(t.sample[static_cast<std::size_t>(i)]));
        }
        for (Eigen::Index i = 0; i < t.rows(); ++i) f.data.terminal(i) = events[static_cast<std::size_t>(i)] != HopEvent::none ? 1 : 0;
        search(
            [&](double penalty) {
              relabel(penalty, [&](Eigen::Index i) { return events[static_cast<std::size_t>(i)]; });
              return tried(retrained(), penalty, "retrain", margin);
            },
            false);
      }
    };
    search_from(*best, best_features, false);
    const RiskCandidate neutral_risk = p.risk_candidates.front();
    // The second base (since 0.15): where no arriving candidate made from the selected one keeps
    // the bound, the same search from the other learner family's best (the averager's or the
    // linear learners'), whose fits fail differently near a hazard — on Itokawa's `risk` (dataset
    // seed 2) the plain learner's retrains collapsed from λ = 2 while the averager's met the bound
    // at λ = 16. Arrival is still measured against the selected policy.
    if (!met_arriving() && other) {
      if (options.status) {
        options.status(fmt::format("risk: no arriving candidate made from {} keeps the bound {:.2f} %: the same search from {} (the best of the "
                                   "other learner family)",
                                   neutral_risk.base, 100.0 * max_hazard,
                                   risk_base_name(other->candidate.spec, other->candidate.learner, other->fqi_options.ridge)));
      }
      search_from(*other, std::make_shared<const Featured>(featurize(family_map[1 - best_family], body->data(), t, scenario, grid.size())), true);
    }
    const double min_success = scenario.risk_healthy_success * neutral_risk.success;
    if (!met_arriving()) {
      // No arriving candidate keeps the bound: the ones that met it on validation without arriving
      // are confirmed, fastest first, until one keeps it. A validation stopped because it could no
      // longer arrive, whose hazards so far could still meet the bound, is flown in full first (its
      // runs so far kept, the rest of the same stream flown: since 0.17; before, again from its
      // first run), so that the order and the bound are those of full validations.
      for (std::size_t k = 0; k < p.risk_candidates.size(); ++k) {
        RiskCandidate& c = p.risk_candidates[k];
        if (c.runs >= total || !could_meet(c)) continue;
        RiskCandidate full = validate_risk(*made_on[k], trained[k].fqi.theta, grid, *sim, scenario, options, c.hazard_penalty, validation_cap,
                                           kRiskValidation, 0.0, &flown[k]);
        full.method = c.method;
        full.margin = c.margin;
        full.base = c.base;
        c = full;
        if (options.status) {
          options.status(fmt::format("risk: hazard penalty {:g} ({}, hazard margin {:g}), which does not arrive, flown in full: hazard {:.2f} % (upper "
                                     "95 % bound {:.2f} %), success {:.1f} %, {} validation runs{}",
                                     c.hazard_penalty, c.method, c.margin, 100.0 * c.hazard, 100.0 * c.hazard_hi, 100.0 * c.success, c.runs,
                                     stopped_because(c)));
        }
      }
      std::vector<std::size_t> order;
      for (std::size_t k = 0; k < p.risk_candidates.size(); ++k) {
        if (passes_validation(p.risk_candidates[k]) && p.risk_candidates[k].confirm_runs == 0) order.push_back(k);
      }
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return faster(p.risk_candidates[a], p.risk_candidates[b]); });
      for (const std::size_t k : order) {
        confirm(k);
        const RiskCandidate& c = p.risk_candidates[k];
        if (options.status) {
          options.status(fmt::format("risk: hazard penalty {:g} ({}, hazard margin {:g}), which does not arrive: confirmation hazard {:.2f} % (upper "
                                     "95 % bound {:.2f} %), {} runs",
                                     c.hazard_penalty, c.method, c.margin, 100.0 * c.confirm_hazard, 100.0 * c.confirm_hazard_hi, c.confirm_runs));
        }
        if (meets(c)) break;
      }
    }
    const RiskChoice choice = choose_hazard_penalty(p.risk_candidates, max_hazard, min_success, pooled_max);
    p.risk_bound_met = choice.outcome != RiskOutcome::not_met;
    p.risk_outcome = risk_outcome_name(choice.outcome);
    const RiskCandidate& c = p.risk_candidates[choice.index];
    p.hazard_penalty = c.hazard_penalty;
    p.risk_method = c.method;
    p.hazard_margin = c.margin;
    *best = std::move(trained[choice.index]);
    best_features = made_on[choice.index];
    if (options.status) {
      switch (choice.outcome) {
        case RiskOutcome::met:
          options.status(fmt::format("risk: hazard penalty {:g} ({}, hazard margin {:g}) chosen (the fastest that arrives and whose bound is ≤ "
                                     "{:.2f} % on validation and confirmation{})",
                                     p.hazard_penalty, p.risk_method, p.hazard_margin, 100.0 * max_hazard,
                                     pooled_max < 1.0 ? fmt::format(", ≤ {:.3f} % on the two pooled", 100.0 * pooled_max) : std::string()));
          break;
        case RiskOutcome::met_not_arriving:
          options.status(fmt::format("risk: only candidates that no longer arrive keep the bound {:.2f} %: the one kept (hazard penalty {:g}, "
                                     "{}) reaches the goal in {:.1f} % of its validation runs, the risk-neutral policy in {:.1f} % (with {:.2f} % "
                                     "hazard). The bound costs the goal here: loosen it, give more time (horizon), or move the goal",
                                     100.0 * max_hazard, p.hazard_penalty, p.risk_method, 100.0 * c.success, 100.0 * neutral_risk.success,
                                     100.0 * neutral_risk.hazard));
          break;
        case RiskOutcome::not_met:
          options.status(fmt::format("risk: no hazard penalty tried meets the bound {:.2f} % (on validation and confirmation); kept the safest "
                                     "({:g}); try larger hazard_penalties or more samples",
                                     100.0 * max_hazard, p.hazard_penalty));
          break;
      }
      if (choice.outcome != RiskOutcome::met_not_arriving && c.success < 0.9) {
        options.status(fmt::format("warning: the policy kept reaches the goal in only {:.1f} % of its validation runs (λ = {:g}: {:.1f} %); "
                                   "the bound costs more than these candidates can pay",
                                   100.0 * c.success, p.risk_candidates.front().hazard_penalty, 100.0 * p.risk_candidates.front().success));
      }
    }
  }
  Trained& r = *best;
  // The time model of the winner, and its table (while its feature map exists: building it again
  // would redo the geodesics).
  {
    FqiOptions fqe = r.fqi_options;
    fqe.ridge = scenario.time_ridge;
    Eigen::MatrixXd fqe_model = fit_time_to_end(best_features->data, t.time_s, r.fqi.theta, scenario.t_max_s, scenario.horizon_s, fqe);
    if (scenario.time_model == "fqe" || !sim) {
      p.time_theta = std::move(fqe_model);
      p.time_model = fmt::format("fqe ridge {:g}", scenario.time_ridge);
    } else {
      TimeModelOptions time_options;
      time_options.runs = scenario.time_rollouts;
      time_options.seed = options.validation_seed;
      time_options.ridges = scenario.time_ridges;
      time_options.correction_bandwidths = scenario.time_correction_bandwidths;
      time_options.correction_shrinkages = scenario.time_correction_shrinkages;
      const TimeModel m = time_model_from_rollouts(*sim, scenario, best_features->map, r.fqi.theta, grid, body->data().mesh, time_options,
                                                   {{fmt::format("fqe ridge {:g}", scenario.time_ridge), fqe_model}});
      p.time_theta = m.time_theta;
      p.time_correction = m.correction;
      p.time_model = m.name;
      if (options.status) {
        std::string tried;
        for (std::size_t k = 0; k < m.tried.size(); ++k) tried += fmt::format("{}{} {:.2f} h", k ? ", " : "", m.tried[k], m.holdout_rmse_s[k] / 3600.0);
        options.status("time model: " + m.name + " (held-out RMS error per candidate: " + tried + ")");
      }
    }
  }
  p.horizon_s = scenario.horizon_s;
  {
    Eigen::VectorXd v;
    Eigen::VectorXi a;
    greedy(best_features->phi_start, r.fqi.theta, v, a);
    p.start_time_s = expected_time(best_features->phi_start, p.time_theta, a, scenario.horizon_s, scenario.start.transpose(), p.time_correction)(0);
  }
  p.table = facet_table(*best_features->map, r.fqi.theta, p.time_theta, p.time_correction, scenario.horizon_s, body->data().mesh);
  p.features = r.candidate.spec;
  p.feature_names = r.names;
  p.theta = r.fqi.theta;
  p.history = r.fqi.history;
  p.start_value = r.start_value;
  p.converged = r.fqi.converged;
  p.snapshot_iterations = r.snapshot_iterations;
  p.snapshots = r.snapshots;
  p.scenario = scenario.name;
  p.scenario_file = scenario.file;
  p.body_digest = info.body_digest;
  p.sample_seed = info.seed;
  p.transitions = t.rows();
  p.grid = grid;
  p.gamma = scenario.gamma;
  p.t_max_s = scenario.t_max_s;
  p.fqi = r.fqi_options;
  p.sites = scenario.sites();
  p.body_physics = surface_features::body_physics(body->parameters());
  p.hop_physics = info.hop_physics;
  return p;
}

}  // namespace

PolicyFile train_policy(const std::shared_ptr<const surface_features::Body>& body, const std::filesystem::path& samples_file,
                        const Scenario& given, const TrainOptions& options, const TrainProgress& progress) {
  if (!body) throw Error("train_policy: no body");
  Scenario scenario = given;
  if (options.max_iterations > 0) scenario.fqi.max_iterations = options.max_iterations;
  if (options.plain_fqi) {
    scenario.fqi.standardize = scenario.fqi.pooled_shrinkage = scenario.fqi.cross_fit = false;
    scenario.fqi.average_last = 1;
  }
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
  if (options.status) {
    const Reachability r = observed_reachability(samples, scenario, body->mesh().faces.rows());
    options.status(r.reachable ? fmt::format("feasibility: the fastest chain of observed hops reaches the goal in {} hop(s), {:.2f} h "
                                             "(optimistic; horizon {:.1f} h)",
                                             r.hops, r.time_s / 3600.0, scenario.horizon_s / 3600.0)
                               : fmt::format("feasibility: no chain of observed hops reaches the goal ({} facets reachable): more "
                                             "samples, or a scenario no policy can solve",
                                             r.facets_reached));
  }
  PolicyFile p = train_checked(body, samples, info, scenario, name, options, progress);
  p.samples_file = name;
  return p;
}

}  // namespace hopnav::rl
