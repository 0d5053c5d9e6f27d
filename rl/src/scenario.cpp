// Scenario files (TOML, through toml++).
#include "hopnav/rl/scenario.hpp"

#include <cmath>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"

namespace hopnav::rl {
namespace {

class Reader {
 public:
  Reader(std::string file, std::string where) : file_(std::move(file)), where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    std::ostringstream s;
    s << where_ << '.' << key << ": " << problem;
    throw InputError(file_, s.str());
  }

  double number(const toml::node& n, const std::string& key) const {
    const std::optional<double> v = n.value<double>();
    if (!v || !std::isfinite(*v)) fail(key, "expected a finite number");
    return *v;
  }
  double positive(const toml::node& n, const std::string& key) const {
    const double v = number(n, key);
    if (v <= 0.0) fail(key, "must be positive");
    return v;
  }
  bool boolean(const toml::node& n, const std::string& key) const {
    if (!n.is_boolean()) fail(key, "expected true or false");
    return *n.value<bool>();
  }
  double non_negative(const toml::node& n, const std::string& key) const {
    const double v = number(n, key);
    if (v < 0.0) fail(key, "must not be negative");
    return v;
  }
  /// A non-empty array of ridge values, none negative.
  std::vector<double> ridges(const toml::node& n, const std::string& key) const {
    const toml::array* a = n.as_array();
    if (!a || a->empty()) fail(key, "expected a non-empty array of ridge values");
    std::vector<double> out;
    for (const toml::node& item : *a) {
      out.push_back(non_negative(item, key));
    }
    return out;
  }
  int integer(const toml::node& n, const std::string& key, int lo, int hi) const {
    // Only an integer node is read as one: toml++ converts a float node (4e40) to int64 with
    // undefined behaviour (found by the scenario fuzzer, tests/fuzz/regressions/scenario).
    const std::optional<std::int64_t> v = n.is_integer() ? n.value<std::int64_t>() : std::nullopt;
    if (!v || *v < lo || *v > hi) {
      std::ostringstream s;
      s << "expected an integer in [" << lo << ", " << hi << "]";
      fail(key, s.str());
    }
    return static_cast<int>(*v);
  }
  std::string text(const toml::node& n, const std::string& key) const {
    if (!n.is_string()) fail(key, "expected a string");
    return *n.value<std::string>();
  }
  Eigen::Vector3d point(const toml::node& n, const std::string& key) const {
    const toml::array* a = n.as_array();
    if (!a || a->size() != 3) fail(key, "expected [x, y, z] in metres");
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) p(i) = number(*a->get(static_cast<std::size_t>(i)), key);
    return p;
  }
  std::vector<surface_features::Site> sites(const toml::node& n, const std::string& key) const {
    const toml::array* a = n.as_array();
    if (!a) fail(key, "expected an array of { centre_m = [x, y, z], radius_m = r }");
    std::vector<surface_features::Site> out;
    for (const toml::node& item : *a) {
      const toml::table* t = item.as_table();
      if (!t) fail(key, "expected an array of { centre_m = [x, y, z], radius_m = r }");
      surface_features::Site site;
      bool centre = false, radius = false;
      for (auto&& [k, v] : *t) {
        const std::string name(k.str());
        if (name == "centre_m") {
          site.centre = point(v, key + ".centre_m");
          centre = true;
        } else if (name == "radius_m") {
          site.radius_m = positive(v, key + ".radius_m");
          radius = true;
        } else {
          fail(key + "." + name, "unknown key (expected centre_m, radius_m)");
        }
      }
      if (!centre || !radius) fail(key, "every region needs centre_m and radius_m");
      out.push_back(site);
    }
    return out;
  }

  void fqi(const toml::table& t, FqiOptions& o) const {
    for (auto&& [k, v] : t) {
      const std::string key = "fqi." + std::string(k.str());
      if (k.str() == "max_iterations") {
        o.max_iterations = integer(v, key, 1, 100000);
      } else if (k.str() == "tolerance") {
        o.tolerance = positive(v, key);
      } else if (k.str() == "ridge") {
        o.ridge = non_negative(v, key);
      } else if (k.str() == "holdout") {
        o.holdout_fraction = number(v, key);
        if (o.holdout_fraction < 0.0 || o.holdout_fraction >= 1.0) fail(key, "must lie in [0, 1)");
      } else if (k.str() == "standardize" || k.str() == "pooled_shrinkage" || k.str() == "cross_fit") {
        (k.str() == "standardize" ? o.standardize : k.str() == "pooled_shrinkage" ? o.pooled_shrinkage : o.cross_fit) = boolean(v, key);
      } else if (k.str() == "pooled_ridge") {
        o.pooled_ridge = non_negative(v, key);
      } else if (k.str() == "average_last") {
        o.average_last = integer(v, key, 1, 100000);
      } else if (k.str() == "init") {
        const std::string init = text(v, key);
        if (init != "goal-radial" && init != "zero") fail(key, "expected \"goal-radial\" or \"zero\"");
        o.goal_radial_init = init == "goal-radial";
      } else {
        fail(key, "unknown key (expected max_iterations, tolerance, ridge, holdout, init, standardize, pooled_shrinkage, pooled_ridge, cross_fit, average_last)");
      }
    }
  }

  /// Applies every key of a [defaults] or [scenarios.NAME] table; `seen` collects what was set.
  void apply(const toml::table& t, Scenario& s, std::set<std::string>& seen) const {
    for (auto&& [k, v] : t) {
      const std::string key(k.str());
      seen.insert(key);
      if (key == "description") {
        s.description = text(v, key);
      } else if (key == "start_m") {
        s.start = point(v, key);
      } else if (key == "goals") {
        s.goals = sites(v, key);
      } else if (key == "hazards") {
        s.hazards = sites(v, key);
      } else if (key == "t_max_hours") {
        s.t_max_s = positive(v, key) * 3600.0;
      } else if (key == "horizon_hours") {
        s.horizon_s = positive(v, key) * 3600.0;
      } else if (key == "gamma") {
        s.gamma = number(v, key);
        if (s.gamma <= 0.0 || s.gamma >= 1.0) fail(key, "must lie in (0, 1)");
      } else if (key == "headings") {
        s.headings = integer(v, key, 1, 360);
      } else if (key == "speeds") {
        s.speeds = integer(v, key, 1, 1000);
      } else if (key == "min_speed_m_s") {
        s.min_speed_m_s = non_negative(v, key);
      } else if (key == "min_speed_fraction") {
        s.min_speed_fraction = number(v, key);
        if (s.min_speed_fraction < 0.0 || s.min_speed_fraction >= 1.0) fail(key, "must lie in [0, 1)");
      } else if (key == "plain_candidate") {
        s.plain_candidate = boolean(v, key);
      } else if (key == "plain_ridge") {
        s.plain_ridge = non_negative(v, key);
      } else if (key == "kernel_candidate") {
        s.kernel_candidate = boolean(v, key);
      } else if (key == "kernel_features") {
        s.kernel_features.clear();
        if (const toml::array* a = v.as_array()) {
          for (const toml::node& item : *a) s.kernel_features.push_back(text(item, key));
          if (s.kernel_features.empty()) fail(key, "expected at least one feature spec");
        } else {
          s.kernel_features.push_back(text(v, key));
        }
      } else if (key == "kernel_ridge") {
        s.kernel_ridge = non_negative(v, key);
      } else if (key == "lspi_candidate") {
        s.lspi_candidate = boolean(v, key);
      } else if (key == "lspi_ridge") {
        s.lspi_ridge = non_negative(v, key);
      } else if (key == "selection_transitions") {
        s.selection_transitions = integer(v, key, 0, 2000000000);
        if (s.selection_transitions > 0 && s.selection_transitions < 1000) fail(key, "must be 0 (never screen) or at least 1000");
      } else if (key == "selection_plateau") {
        s.selection_plateau = number(v, key);
        if (!(s.selection_plateau == 0.0 || (s.selection_plateau > 1.0 && s.selection_plateau <= 100.0))) {
          fail(key, "must be 0 (no plateau check) or a factor in (1, 100]");
        }
      } else if (key == "lspi_iterations") {
        s.lspi_iterations = integer(v, key, 1, 1000);
      } else if (key == "lspi_tolerance") {
        s.lspi_tolerance = number(v, key);
        if (!(s.lspi_tolerance > 0.0 && s.lspi_tolerance < 1.0)) fail(key, "must lie in (0, 1)");
      } else if (key == "hazard_penalty") {
        s.hazard_penalty = number(v, key);
        if (!(s.hazard_penalty > 0.0)) fail(key, "must be positive");
      } else if (key == "max_hazard") {
        s.max_hazard = number(v, key);
        if (!(s.max_hazard >= 0.0 && s.max_hazard < 1.0)) fail(key, "must lie in [0, 1) (0: no bound)");
      } else if (key == "hazard_penalties") {
        s.hazard_penalties = ridges(v, key);
        for (const double l : s.hazard_penalties) {
          if (!(l > 0.0)) fail(key, "penalties must be positive");
        }
      } else if (key == "hazard_margins") {
        s.hazard_margins = ridges(v, key);
        for (const double m : s.hazard_margins) {
          if (!(m >= 0.0 && m <= 10.0)) fail(key, "margins must lie in [0, 10] (fractions of each hazard's radius)");
        }
      } else if (key == "risk_validation_runs") {
        s.risk_validation_runs = integer(v, key, 10, 10000000);
      } else if (key == "risk_test_runs") {
        s.risk_test_runs = integer(v, key, 0, 10000000);
      } else if (key == "risk_healthy_success") {
        s.risk_healthy_success = number(v, key);
        if (!(s.risk_healthy_success >= 0.0 && s.risk_healthy_success <= 1.0)) fail(key, "must lie in [0, 1] (a fraction of the risk-neutral success)");
      } else if (key == "risk_bisections") {
        s.risk_bisections = integer(v, key, 0, 20);
      } else if (key == "risk_retrain_iterations") {
        s.risk_retrain_iterations = integer(v, key, 0, 100000);
      } else if (key == "time_ridge") {
        s.time_ridge = non_negative(v, key);
      } else if (key == "time_model") {
        const auto text = v.value<std::string>();
        if (!text || (*text != "rollouts" && *text != "fqe")) fail(key, "expected \"rollouts\" or \"fqe\"");
        s.time_model = *text;
      } else if (key == "time_rollouts") {
        s.time_rollouts = integer(v, key, 1, 10000000);
      } else if (key == "time_ridges") {
        s.time_ridges = ridges(v, key);
      } else if (key == "time_correction_bandwidths") {
        s.time_correction_bandwidths = ridges(v, key);
        for (const double b : s.time_correction_bandwidths) {
          if (!(b > 0.0)) fail(key, "widths must be positive (fractions of the volume-equivalent radius)");
        }
      } else if (key == "time_correction_shrinkages") {
        s.time_correction_shrinkages = ridges(v, key);
      } else if (key == "ridge_candidates") {
        s.ridge_candidates = ridges(v, key);
      } else if (key == "features") {
        s.features = text(v, key);
      } else if (key == "feature_candidates") {
        const toml::array* a = v.as_array();
        if (!a) fail(key, "expected an array of feature specs");
        s.feature_candidates.clear();
        for (const toml::node& item : *a) s.feature_candidates.push_back(text(item, key));
      } else if (key == "fqi") {
        if (!v.is_table()) fail(key, "expected a table");
        fqi(*v.as_table(), s.fqi);
      } else {
        fail(key, "unknown key");
      }
    }
  }

 private:
  std::string file_, where_;
};

toml::table parse(const std::filesystem::path& file) {
  const std::string text = core::read_file(file, std::uintmax_t{16} << 20);
  try {
    return toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << "line " << e.source().begin.line << ": " << e.description();
    throw InputError(file.string(), s.str());
  }
}

const toml::table& scenarios_table(const toml::table& root, const std::string& file) {
  const toml::table* t = root["scenarios"].as_table();
  if (!t || t->empty()) throw InputError(file, "no [scenarios.NAME] tables");
  for (auto&& [k, v] : root) {
    if (k.str() != "scenarios" && k.str() != "defaults" && k.str() != "shape") {
      throw InputError(file, "unknown top-level key '" + std::string(k.str()) + "' (expected shape, [defaults], [scenarios.NAME])");
    }
  }
  return *t;
}

}  // namespace

std::vector<surface_features::Site> Scenario::sites() const {
  std::vector<surface_features::Site> all = goals;
  all.insert(all.end(), hazards.begin(), hazards.end());
  return all;
}

std::vector<std::string> scenario_names(const std::filesystem::path& file) {
  const toml::table root = parse(file);
  std::vector<std::string> names;
  for (auto&& [k, v] : scenarios_table(root, file.string())) names.emplace_back(k.str());
  return names;
}

Scenario load_scenario(const std::string& reference) {
  std::string path = reference, name;
  std::error_code exists_error;  // a name too long for the file system is simply not a file
  // FILE:NAME, unless the colon belongs to the path (no scenario name contains '/').
  if (const auto colon = reference.rfind(':'); colon != std::string::npos && reference.find('/', colon) == std::string::npos &&
                                               !std::filesystem::exists(reference, exists_error)) {
    path = reference.substr(0, colon);
    name = reference.substr(colon + 1);
  }
  const toml::table root = parse(path);
  const toml::table& all = scenarios_table(root, path);
  if (name.empty()) {
    if (all.size() != 1) {
      std::string names;
      for (auto&& [k, v] : all) names += (names.empty() ? "" : ", ") + std::string(k.str());
      throw InputError(path, "holds several scenarios (" + names + "): choose one with FILE:NAME");
    }
    name = std::string(all.cbegin()->first.str());
  }
  const toml::table* own = all[name].as_table();
  if (!own) throw InputError(path, "no scenario '" + name + "'");
  Scenario s;
  s.name = name;
  s.file = path;
  if (const auto shape = root["shape"]; shape) {
    if (!shape.is_string()) throw InputError(path, "shape: expected the shape model's file name");
    s.shape = *shape.value<std::string>();
  }
  std::set<std::string> seen;
  if (const toml::table* defaults = root["defaults"].as_table()) Reader(path, "defaults").apply(*defaults, s, seen);
  Reader(path, "scenarios." + name).apply(*own, s, seen);
  const Reader r(path, "scenarios." + name);
  if (!seen.count("start_m")) r.fail("start_m", "missing (the start point [m])");
  if (s.goals.empty()) r.fail("goals", "at least one goal region is needed");
  if (s.horizon_s <= 0.0) r.fail("horizon_hours", "must be positive");
  return s;
}

void check_scenario_body(const Scenario& scenario, const std::string& body_source) {
  if (scenario.shape.empty()) return;
  const std::string made_from = std::filesystem::path(body_source).filename().string();
  if (made_from != scenario.shape) {
    throw InputError(scenario.file, "scenario '" + scenario.name + "' was written for " + scenario.shape + ", but the body file was made from " +
                                        (made_from.empty() ? std::string("an unnamed shape") : made_from));
  }
}

}  // namespace hopnav::rl
