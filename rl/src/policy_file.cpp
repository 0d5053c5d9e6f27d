#include "hopnav/rl/policy_file.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/core/version.hpp"

namespace hopnav::rl {
namespace {

// Version 2 (hopnav 0.3): records hop_physics, the hop options its samples were flown with.
// Version 3 (hopnav 0.4): the learner's options (fqi_standardize, fqi_pooled_shrinkage,
// fqi_pooled_ridge, fqi_cross_fit, fqi_average_last), /training/value_delta and the candidates' validation figures.
// Version 4 (hopnav 0.5): the time model (/time_theta, time_model, start_time_s, /table/time_s).
// Version 5 (hopnav 0.6): its surface-local correction (/time_correction); the risk bound
// (max_hazard, hazard_penalty, risk_bound_met, /risk/candidates). Optional since 0.11: risk_outcome,
// /risk/confirmation_runs_hazard_hi_success. Optional since 0.10: /selection transitions; since
// 0.13: /selection plateau_lo and neighbour_of (the selection's plateau check); since 0.16:
// risk_test_runs and risk_pooled_max (room for a test); since 0.17: risk_retrain_iterations.
const core::FileFormat kFormat{"hopnav-policy", 5, "policy file", " (re-run hopnav train)"};

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : "\n") + s;
  return out;
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

void write_vector(core::H5File& f, const std::string& name, const std::vector<double>& v) { f.write(name, v.data(), {v.size()}); }

}  // namespace

void save_policy_file(const std::filesystem::path& path, const PolicyFile& p) {
  core::AtomicFile file(path);
  {
    core::H5File f(file.temp_path(), core::H5File::Mode::create);
    core::stamp_format(f, kFormat);
    f.set_attribute("/", "scenario", p.scenario);
    f.set_attribute("/", "scenario_file", p.scenario_file);
    f.set_attribute("/", "body_digest", p.body_digest);
    f.set_attribute("/", "body_physics", p.body_physics);
    f.set_attribute("/", "hop_physics", p.hop_physics);
    f.set_attribute("/", "samples_file", p.samples_file);
    f.set_attribute("/", "sample_seed", static_cast<std::int64_t>(p.sample_seed));
    f.set_attribute("/", "transitions", p.transitions);
    f.set_attribute("/", "features", p.features);
    f.set_attribute("/", "feature_names", join(p.feature_names));
    f.set_attribute("/", "headings", static_cast<std::int64_t>(p.grid.headings));
    f.set_attribute("/", "speeds", static_cast<std::int64_t>(p.grid.speeds));
    f.set_attribute("/", "v_min_m_s", p.grid.v_min_m_s);
    f.set_attribute("/", "v_max_m_s", p.grid.v_max_m_s);
    f.set_attribute("/", "gamma", p.gamma);
    f.set_attribute("/", "t_max_s", p.t_max_s);
    f.set_attribute("/", "horizon_s", p.horizon_s);
    f.set_attribute("/", "time_model", p.time_model);
    f.set_attribute("/", "start_time_s", p.start_time_s);
    f.set_attribute("/", "fqi_ridge", p.fqi.ridge);
    f.set_attribute("/", "fqi_tolerance", p.fqi.tolerance);
    f.set_attribute("/", "fqi_max_iterations", static_cast<std::int64_t>(p.fqi.max_iterations));
    f.set_attribute("/", "fqi_holdout", p.fqi.holdout_fraction);
    f.set_attribute("/", "fqi_standardize", static_cast<std::int64_t>(p.fqi.standardize));
    f.set_attribute("/", "fqi_pooled_shrinkage", static_cast<std::int64_t>(p.fqi.pooled_shrinkage));
    f.set_attribute("/", "fqi_cross_fit", static_cast<std::int64_t>(p.fqi.cross_fit));
    f.set_attribute("/", "fqi_pooled_ridge", p.fqi.pooled_ridge);
    f.set_attribute("/", "fqi_average_last", static_cast<std::int64_t>(p.fqi.average_last));
    f.set_attribute("/", "fqi_init", std::string(p.fqi.goal_radial_init ? "goal-radial" : "zero"));
    f.set_attribute("/", "learner", std::string(learner_name(p.fqi)));
    f.set_attribute("/", "converged", static_cast<std::int64_t>(p.converged));
    f.set_attribute("/", "max_hazard", p.max_hazard);
    f.set_attribute("/", "hazard_penalty", p.hazard_penalty);
    f.set_attribute("/", "risk_bound_met", static_cast<std::int64_t>(p.risk_bound_met));
    f.set_attribute("/", "risk_method", p.risk_method);
    f.set_attribute("/", "risk_outcome", p.risk_outcome);
    f.set_attribute("/", "hazard_margin", p.hazard_margin);
    f.set_attribute("/", "risk_test_runs", static_cast<std::int64_t>(p.risk_test_runs));
    f.set_attribute("/", "risk_pooled_max", p.risk_pooled_max);
    f.set_attribute("/", "risk_retrain_iterations", static_cast<std::int64_t>(p.risk_retrain_iterations));
    {
      Eigen::MatrixXd risk(static_cast<Eigen::Index>(p.risk_candidates.size()), 6);
      for (std::size_t k = 0; k < p.risk_candidates.size(); ++k) {
        const RiskCandidate& c = p.risk_candidates[k];
        risk.row(static_cast<Eigen::Index>(k)) << c.hazard_penalty, static_cast<double>(c.runs), c.hazard, c.hazard_hi, c.success, c.mean_time_h;
      }
      f.create_group("/risk");
      std::vector<std::string> methods;
      for (const RiskCandidate& c : p.risk_candidates) methods.push_back(c.method);
      f.set_attribute("/risk", "methods", join(methods));
      std::vector<double> margins;
      for (const RiskCandidate& c : p.risk_candidates) margins.push_back(c.margin);
      if (!margins.empty()) f.set_attribute("/risk", "margins", margins);
      std::vector<std::string> bases;
      for (const RiskCandidate& c : p.risk_candidates) bases.push_back(c.base);
      // (Written where every candidate names one: a list with an empty line would not split back.)
      if (!bases.empty() && std::none_of(bases.begin(), bases.end(), [](const std::string& b) { return b.empty(); })) {
        f.set_attribute("/risk", "bases", join(bases));
      }
      core::write_matrix(f, "/risk/penalty_runs_hazard_hi_success_time_h", risk);
      Eigen::MatrixXd confirmation(static_cast<Eigen::Index>(p.risk_candidates.size()), 4);
      for (std::size_t k = 0; k < p.risk_candidates.size(); ++k) {
        const RiskCandidate& c = p.risk_candidates[k];
        confirmation.row(static_cast<Eigen::Index>(k)) << static_cast<double>(c.confirm_runs), c.confirm_hazard, c.confirm_hazard_hi, c.confirm_success;
      }
      core::write_matrix(f, "/risk/confirmation_runs_hazard_hi_success", confirmation);
    }
    std::vector<double> sites;
    for (const auto& s : p.sites) sites.insert(sites.end(), {s.centre(0), s.centre(1), s.centre(2), s.radius_m});
    f.set_attribute("/", "sites_xyz_radius", sites);
    // theta row-major F × A: column a holds action a's parameters.
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> theta = p.theta;
    f.write("/theta", theta.data(), {static_cast<std::uint64_t>(theta.rows()), static_cast<std::uint64_t>(theta.cols())});
    if (p.time_theta.rows() != p.theta.rows() || p.time_theta.cols() != p.theta.cols()) {
      throw InternalError("policy file: the time model has another shape than theta");
    }
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> time_theta = p.time_theta;
    f.write("/time_theta", time_theta.data(), {static_cast<std::uint64_t>(theta.rows()), static_cast<std::uint64_t>(theta.cols())});
    const TimeCorrection& tc = p.time_correction;
    if (tc.sum_s.size() != tc.points.rows() || tc.count.size() != tc.points.rows()) throw InternalError("policy file: the time correction's arrays differ in length");
    f.create_group("/time_correction");
    f.set_attribute("/time_correction", "bandwidth_m", tc.bandwidth_m);
    f.set_attribute("/time_correction", "shrinkage", tc.shrinkage);
    core::write_matrix(f, "/time_correction/points_m", tc.points);
    core::write_matrix(f, "/time_correction/sum_s", tc.sum_s);
    core::write_matrix(f, "/time_correction/count", tc.count);
    std::vector<double> delta, vdelta, train, hold, secs;
    for (const FqiIteration& it : p.history) {
      delta.push_back(it.max_delta);
      vdelta.push_back(it.value_delta);
      train.push_back(it.train_residual);
      hold.push_back(it.holdout_residual);
      secs.push_back(it.seconds);
    }
    write_vector(f, "/training/max_delta", delta);
    write_vector(f, "/training/value_delta", vdelta);
    write_vector(f, "/training/train_residual", train);
    write_vector(f, "/training/holdout_residual", hold);
    write_vector(f, "/training/seconds", secs);
    write_vector(f, "/training/start_value", p.start_value);
    if (p.snapshots.size() != p.snapshot_iterations.size()) throw InternalError("policy file: snapshots and their iterations differ in number");
    std::vector<double> flat;
    for (const Eigen::MatrixXd& t : p.snapshots) {
      if (t.rows() != p.theta.rows() || t.cols() != p.theta.cols()) throw InternalError("policy file: a snapshot has another shape than theta");
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = t;
      flat.insert(flat.end(), r.data(), r.data() + r.size());
    }
    f.write("/training/theta_snapshots", flat.data(),
            {p.snapshots.size(), static_cast<std::uint64_t>(p.theta.rows()), static_cast<std::uint64_t>(p.theta.cols())});
    std::vector<std::int32_t> its(p.snapshot_iterations.begin(), p.snapshot_iterations.end());
    f.write("/training/snapshot_iterations", its.data(), {its.size()});
    f.create_group("/selection");
    std::vector<std::string> specs, learners;
    std::vector<double> cand, val;
    for (const FeatureCandidate& c : p.candidates) {
      specs.push_back(c.spec);
      learners.push_back(c.learner);
      cand.insert(cand.end(), {static_cast<double>(c.features), static_cast<double>(c.iterations), c.train_residual, c.holdout_residual});
      val.insert(val.end(), {c.ridge, static_cast<double>(c.validation_runs), c.validation_success, c.validation_success_lo,
                             c.validation_mean_time_h, c.start_value});
    }
    f.set_attribute("/selection", "specs", join(specs));
    f.set_attribute("/selection", "learners", join(learners));
    std::vector<double> rows;
    for (const FeatureCandidate& c : p.candidates) rows.push_back(static_cast<double>(c.transitions));
    if (!rows.empty()) f.set_attribute("/selection", "transitions", rows);
    std::vector<double> plateau, neighbour;
    for (const FeatureCandidate& c : p.candidates) {
      plateau.push_back(c.plateau_lo);
      neighbour.push_back(static_cast<double>(c.neighbour_of));
    }
    if (!plateau.empty()) {
      f.set_attribute("/selection", "plateau_lo", plateau);
      f.set_attribute("/selection", "neighbour_of", neighbour);
    }
    f.write("/selection/features_iterations_train_holdout", cand.data(), {p.candidates.size(), 4});
    f.write("/selection/ridge_runs_success_lo_time_h_start_value", val.data(), {p.candidates.size(), 6});
    f.write("/table/best_action", p.table.best_action.data(), {static_cast<std::uint64_t>(p.table.best_action.size())});
    f.write("/table/value", p.table.value.data(), {static_cast<std::uint64_t>(p.table.value.size())});
    f.write("/table/time_s", p.table.time_s.data(), {static_cast<std::uint64_t>(p.table.time_s.size())});
  }
  file.commit();
}

PolicyFile load_policy_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  core::require_regular_file(path);
  const core::H5File f(path, core::H5File::Mode::read);
  core::check_format(f, kFormat);
  auto text = [&](const char* key) {
    const auto v = f.string_attribute("/", key);
    if (!v) throw InputError(name, std::string("missing attribute ") + key);
    return *v;
  };
  auto number = [&](const char* key) {
    const auto v = f.double_attribute("/", key);
    if (!v) throw InputError(name, std::string("missing attribute ") + key);
    return *v;
  };
  auto integer = [&](const char* key) {
    const auto v = f.int_attribute("/", key);
    if (!v) throw InputError(name, std::string("missing attribute ") + key);
    return *v;
  };
  PolicyFile p;
  p.scenario = text("scenario");
  p.scenario_file = text("scenario_file");
  p.body_digest = text("body_digest");
  p.body_physics = text("body_physics");
  p.hop_physics = text("hop_physics");
  (void)dynamics::parse_hop_options(p.hop_physics, name);
  p.samples_file = text("samples_file");
  p.sample_seed = static_cast<std::uint64_t>(integer("sample_seed"));
  p.transitions = integer("transitions");
  p.features = text("features");
  p.feature_names = split(text("feature_names"));
  p.grid = checked_action_grid(integer("headings"), integer("speeds"), number("v_min_m_s"), number("v_max_m_s"), name);
  p.gamma = number("gamma");
  p.t_max_s = number("t_max_s");
  p.horizon_s = number("horizon_s");
  p.time_model = text("time_model");
  p.start_time_s = number("start_time_s");
  p.fqi.ridge = number("fqi_ridge");
  p.fqi.tolerance = number("fqi_tolerance");
  p.fqi.max_iterations = static_cast<int>(integer("fqi_max_iterations"));
  p.fqi.holdout_fraction = number("fqi_holdout");
  p.fqi.goal_radial_init = text("fqi_init") == "goal-radial";
  // Absent in files written before LSPI existed (the same layout otherwise): FQI.
  const std::string learner = f.string_attribute("/", "learner").value_or("robust");
  if (learner != "robust" && learner != "plain" && learner != "lspi" && learner != "kernel") {
    throw InputError(name, "unknown learner '" + learner + "'");
  }
  p.fqi.method = learner == "lspi" ? FqiOptions::Method::lspi : learner == "kernel" ? FqiOptions::Method::averager : FqiOptions::Method::fqi;
  p.fqi.standardize = integer("fqi_standardize") != 0;
  p.fqi.pooled_shrinkage = integer("fqi_pooled_shrinkage") != 0;
  p.fqi.cross_fit = integer("fqi_cross_fit") != 0;
  p.fqi.pooled_ridge = number("fqi_pooled_ridge");
  p.fqi.average_last = static_cast<int>(integer("fqi_average_last"));
  p.converged = integer("converged") != 0;
  p.max_hazard = number("max_hazard");
  p.hazard_penalty = number("hazard_penalty");
  p.risk_bound_met = integer("risk_bound_met") != 0;
  p.risk_method = text("risk_method");
  // Since 0.11; before, a bound was met or not.
  p.risk_outcome = f.string_attribute("/", "risk_outcome").value_or(p.risk_bound_met ? "met" : "not met");
  if (p.risk_outcome != risk_outcome_name(RiskOutcome::met) && p.risk_outcome != risk_outcome_name(RiskOutcome::met_not_arriving) &&
      p.risk_outcome != risk_outcome_name(RiskOutcome::not_met)) {
    throw InputError(name, "unknown risk_outcome '" + p.risk_outcome + "'");
  }
  if ((p.risk_outcome != "not met") != p.risk_bound_met) throw InputError(name, "risk_outcome contradicts risk_bound_met");
  p.hazard_margin = f.double_attribute("/", "hazard_margin").value_or(0.0);
  // Since 0.16 (room for a test); absent: none.
  p.risk_test_runs = static_cast<int>(f.int_attribute("/", "risk_test_runs").value_or(0));
  p.risk_pooled_max = f.double_attribute("/", "risk_pooled_max").value_or(1.0);
  if (p.risk_test_runs < 0 || !(p.risk_pooled_max >= 0.0 && p.risk_pooled_max <= 1.0)) throw InputError(name, "bad risk_test_runs or risk_pooled_max");
  // Since 0.17 (warm-started retrains); absent: from scratch.
  p.risk_retrain_iterations = static_cast<int>(f.int_attribute("/", "risk_retrain_iterations").value_or(0));
  if (p.risk_retrain_iterations < 0) throw InputError(name, "bad risk_retrain_iterations");
  if (!(p.hazard_margin >= 0.0 && p.hazard_margin <= 10.0)) throw InputError(name, "bad hazard_margin");
  if (p.risk_method != "retrain" && p.risk_method != "critic") throw InputError(name, "unknown risk_method '" + p.risk_method + "'");
  if (!(p.max_hazard >= 0.0 && p.max_hazard < 1.0) || !(p.hazard_penalty > 0.0) || !std::isfinite(p.hazard_penalty)) {
    throw InputError(name, "bad max_hazard or hazard_penalty");
  }
  {
    const Eigen::MatrixXd risk = core::read_matrix(f, "/risk/penalty_runs_hazard_hi_success_time_h", -1, 6);
    const std::vector<std::string> methods = split(f.string_attribute("/risk", "methods").value_or(""));
    if (methods.size() != static_cast<std::size_t>(risk.rows())) throw InputError(name, "/risk methods do not match its candidates");
    // Since 0.8 (constraint tightening); a 0.7 file's candidates all flew the hazards as they are.
    const std::vector<double> margins = f.doubles_attribute("/risk", "margins").value_or(std::vector<double>(methods.size(), 0.0));
    if (margins.size() != methods.size()) throw InputError(name, "/risk margins do not match its candidates");
    // Since 0.15 (a second base); absent: every candidate was made from the policy's own.
    const std::optional<std::string> bases_text = f.string_attribute("/risk", "bases");
    const std::vector<std::string> bases = bases_text ? split(*bases_text) : std::vector<std::string>(methods.size());
    if (bases.size() != methods.size()) throw InputError(name, "/risk bases do not match its candidates");
    // Since 0.11 (the confirmation stream); absent: none was flown.
    const Eigen::MatrixXd confirmation = f.exists("/risk/confirmation_runs_hazard_hi_success")
                                             ? core::read_matrix(f, "/risk/confirmation_runs_hazard_hi_success", risk.rows(), 4)
                                             : Eigen::MatrixXd::Zero(risk.rows(), 4);
    for (Eigen::Index k = 0; k < risk.rows(); ++k) {
      const std::string& m = methods[static_cast<std::size_t>(k)];
      if (m != "retrain" && m != "critic") throw InputError(name, "/risk names an unknown method '" + m + "'");
      if (!(risk(k, 0) > 0.0 && risk(k, 1) >= 0.0 && risk(k, 1) <= 1e9 && risk(k, 2) >= 0.0 && risk(k, 2) <= 1.0 && risk(k, 4) >= 0.0 && risk(k, 4) <= 1.0)) {
        throw InputError(name, "/risk holds a bad penalty, run count or rate");
      }
      const double margin = margins[static_cast<std::size_t>(k)];
      if (!(margin >= 0.0 && margin <= 10.0)) throw InputError(name, "/risk holds a bad hazard margin");
      const auto rate = [](double x) { return x >= 0.0 && x <= 1.0; };
      if (!(confirmation(k, 0) >= 0.0 && confirmation(k, 0) <= 1e9 && rate(confirmation(k, 1)) && rate(confirmation(k, 2)) && rate(confirmation(k, 3)))) {
        throw InputError(name, "/risk holds a bad confirmation run count or rate");
      }
      RiskCandidate c{risk(k, 0), m, static_cast<int>(risk(k, 1)), risk(k, 2), risk(k, 3), risk(k, 4), risk(k, 5), margin};
      c.base = bases[static_cast<std::size_t>(k)];
      c.confirm_runs = static_cast<int>(confirmation(k, 0));
      c.confirm_hazard = confirmation(k, 1);
      c.confirm_hazard_hi = confirmation(k, 2);
      c.confirm_success = confirmation(k, 3);
      p.risk_candidates.push_back(c);
    }
  }
  if (!(p.gamma > 0.0 && p.gamma < 1.0) || !(p.t_max_s > 0.0) || !(p.horizon_s > 0.0)) {
    throw InputError(name, "bad gamma, t_max_s or horizon_s");
  }
  const auto site_values = f.doubles_attribute("/", "sites_xyz_radius");
  if (!site_values) throw InputError(name, "missing attribute sites_xyz_radius");
  const std::vector<double>& sites = *site_values;
  if (sites.size() % 4) throw InputError(name, "sites_xyz_radius is not a list of (x, y, z, r)");
  for (std::size_t i = 3; i < sites.size(); i += 4) {
    if (!(sites[i] > 0.0) || !std::isfinite(sites[i - 1]) || !std::isfinite(sites[i - 2]) || !std::isfinite(sites[i - 3])) {
      throw InputError(name, "a site has a non-finite centre or a radius that is not positive");
    }
  }
  for (std::size_t i = 0; i < sites.size(); i += 4) p.sites.push_back({Eigen::Vector3d(sites[i], sites[i + 1], sites[i + 2]), sites[i + 3]});
  std::vector<std::uint64_t> shape;
  const std::vector<double> theta = f.read_doubles("/theta", &shape);
  if (shape.size() != 2 || shape[1] != static_cast<std::uint64_t>(p.grid.size()) || shape[0] != p.feature_names.size() || shape[0] == 0) {
    throw InputError(name, "/theta does not match the feature names and the action grid");
  }
  p.theta = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      theta.data(), static_cast<Eigen::Index>(shape[0]), static_cast<Eigen::Index>(shape[1]));
  if (!p.theta.allFinite()) throw InputError(name, "/theta holds non-finite values");
  std::vector<std::uint64_t> tshape;
  const std::vector<double> time_theta = f.read_doubles("/time_theta", &tshape);
  if (tshape != shape) throw InputError(name, "/time_theta does not match /theta");
  p.time_theta = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      time_theta.data(), static_cast<Eigen::Index>(shape[0]), static_cast<Eigen::Index>(shape[1]));
  if (!p.time_theta.allFinite()) throw InputError(name, "/time_theta holds non-finite values");
  {
    TimeCorrection& c = p.time_correction;
    const auto bandwidth = f.double_attribute("/time_correction", "bandwidth_m"), shrinkage = f.double_attribute("/time_correction", "shrinkage");
    if (!bandwidth || !shrinkage || !(*bandwidth >= 0.0) || !std::isfinite(*bandwidth) || !(*shrinkage >= 0.0) || !std::isfinite(*shrinkage)) {
      throw InputError(name, "/time_correction lacks a bandwidth_m or shrinkage that is finite and not negative");
    }
    c.bandwidth_m = *bandwidth;
    c.shrinkage = *shrinkage;
    c.points = core::read_matrix(f, "/time_correction/points_m", -1, 3);
    c.sum_s = core::read_matrix(f, "/time_correction/sum_s", c.points.rows(), 1);
    c.count = core::read_matrix(f, "/time_correction/count", c.points.rows(), 1);
    if (c.count.size() > 0 && !(c.count.minCoeff() > 0.0)) throw InputError(name, "/time_correction/count holds counts that are not positive");
  }
  const auto delta = f.read_doubles("/training/max_delta"), train = f.read_doubles("/training/train_residual"),
             hold = f.read_doubles("/training/holdout_residual"), secs = f.read_doubles("/training/seconds"),
             vdelta = f.read_doubles("/training/value_delta");
  if (train.size() != delta.size() || hold.size() != delta.size() || secs.size() != delta.size() || vdelta.size() != delta.size()) {
    throw InputError(name, "/training lengths differ");
  }
  for (std::size_t i = 0; i < delta.size(); ++i) p.history.push_back({static_cast<int>(i + 1), delta[i], train[i], hold[i], secs[i], vdelta[i]});
  p.start_value = f.read_doubles("/training/start_value");
  const std::vector<std::int32_t> its = f.read_int32("/training/snapshot_iterations");
  std::vector<std::uint64_t> sshape;
  const std::vector<double> snaps = f.read_doubles("/training/theta_snapshots", &sshape);
  if (sshape.size() != 3 || sshape[0] != its.size() || sshape[1] != static_cast<std::uint64_t>(p.theta.rows()) ||
      sshape[2] != static_cast<std::uint64_t>(p.theta.cols())) {
    throw InputError(name, "/training/theta_snapshots does not match theta and its iterations");
  }
  const std::size_t per = static_cast<std::size_t>(p.theta.size());
  for (std::size_t k = 0; k < its.size(); ++k) {
    p.snapshot_iterations.push_back(its[k]);
    p.snapshots.push_back(Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        snaps.data() + k * per, p.theta.rows(), p.theta.cols()));
  }
  const std::vector<std::string> specs = split(f.string_attribute("/selection", "specs").value_or(""));
  const std::vector<double> cand = f.read_doubles("/selection/features_iterations_train_holdout", &shape);
  const std::vector<double> val = f.read_doubles("/selection/ridge_runs_success_lo_time_h_start_value");
  const std::vector<std::string> learners = split(f.string_attribute("/selection", "learners").value_or(""));
  if (cand.size() != 4 * specs.size() || val.size() != 6 * specs.size() || learners.size() != specs.size()) {
    throw InputError(name, "/selection does not match its specs");
  }
  // (Since 0.10; absent before: every candidate saw all the transitions.)
  const std::vector<double> rows = f.doubles_attribute("/selection", "transitions").value_or(std::vector<double>(specs.size(), 0.0));
  if (rows.size() != specs.size()) throw InputError(name, "/selection transitions does not match its specs");
  // (Since 0.13, both or neither; absent before: no candidate was plateau-checked.)
  const std::optional<std::vector<double>> plateau_read = f.doubles_attribute("/selection", "plateau_lo"),
                                           neighbour_read = f.doubles_attribute("/selection", "neighbour_of");
  if (plateau_read.has_value() != neighbour_read.has_value()) throw InputError(name, "/selection has one of plateau_lo and neighbour_of without the other");
  const std::vector<double> plateau = plateau_read.value_or(std::vector<double>(specs.size(), std::numeric_limits<double>::quiet_NaN()));
  const std::vector<double> neighbour = neighbour_read.value_or(std::vector<double>(specs.size(), -1.0));
  if (plateau.size() != specs.size()) throw InputError(name, "/selection plateau_lo does not match its specs");
  if (neighbour.size() != specs.size()) throw InputError(name, "/selection neighbour_of does not match its specs");
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const double count = cand[4 * i], iterations = cand[4 * i + 1], runs = val[6 * i + 1];
    if (!(rows[i] >= 0.0 && rows[i] <= 1e12)) throw InputError(name, "/selection holds a bad transition count");
    if (!(count >= 0.0 && count <= 1e9 && iterations >= 0.0 && iterations <= 1e9 && runs >= 0.0 && runs <= 1e9)) {
      throw InputError(name, "/selection holds a bad feature, iteration or run count");
    }
    FeatureCandidate c{specs[i], static_cast<int>(count), static_cast<int>(iterations), cand[4 * i + 2], cand[4 * i + 3]};
    if (learners[i] != "robust" && learners[i] != "plain" && learners[i] != "lspi" && learners[i] != "kernel") throw InputError(name, "/selection names an unknown learner '" + learners[i] + "'");
    c.learner = learners[i];
    c.ridge = val[6 * i];
    c.validation_runs = static_cast<int>(runs);
    c.validation_success = val[6 * i + 2];
    c.validation_success_lo = val[6 * i + 3];
    c.validation_mean_time_h = val[6 * i + 4];
    c.start_value = val[6 * i + 5];
    c.transitions = static_cast<std::int64_t>(rows[i]);
    if (!(std::isnan(plateau[i]) || (plateau[i] >= 0.0 && plateau[i] <= 1.0))) throw InputError(name, "/selection holds a bad plateau_lo");
    if (!(neighbour[i] == -1.0 || (neighbour[i] >= 0.0 && neighbour[i] < static_cast<double>(i) && neighbour[i] == std::floor(neighbour[i]) &&
                                   neighbour[static_cast<std::size_t>(neighbour[i])] == -1.0))) {
      throw InputError(name, "/selection holds a bad neighbour_of (not an earlier candidate of the selection)");
    }
    if (neighbour[i] >= 0.0 && !std::isnan(plateau[i])) throw InputError(name, "/selection gives a plateau retrain a plateau_lo of its own");
    c.plateau_lo = plateau[i];
    c.neighbour_of = static_cast<int>(neighbour[i]);
    p.candidates.push_back(c);
  }
  const std::vector<std::int32_t> best = f.read_int32("/table/best_action");
  const std::vector<double> value = f.read_doubles("/table/value"), time = f.read_doubles("/table/time_s");
  if (best.size() != value.size() || time.size() != value.size()) throw InputError(name, "/table lengths differ");
  p.table.time_s = Eigen::Map<const Eigen::VectorXd>(time.data(), static_cast<Eigen::Index>(time.size()));
  if (!p.table.time_s.allFinite() || (p.table.time_s.size() > 0 && p.table.time_s.minCoeff() < 0.0)) {
    throw InputError(name, "/table/time_s holds negative or non-finite times");
  }
  p.table.best_action = Eigen::Map<const Eigen::VectorXi>(best.data(), static_cast<Eigen::Index>(best.size()));
  p.table.value = Eigen::Map<const Eigen::VectorXd>(value.data(), static_cast<Eigen::Index>(value.size()));
  if (p.table.best_action.size() > 0 && (p.table.best_action.minCoeff() < 0 || p.table.best_action.maxCoeff() >= p.grid.size())) {
    throw InputError(name, "/table/best_action out of the action grid");
  }
  return p;
}

}  // namespace hopnav::rl
