// Hops, scenarios, policies, episodes and the pipeline stages (sample, train, evaluate), over
// the same library calls as the CLI. Long calls release the GIL.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <tbb/parallel_for.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/rl/calibration.hpp"
#include "hopnav/rl/episode.hpp"
#include "hopnav/rl/evaluate.hpp"
#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/localization.hpp"
#include "hopnav/rl/open_policy.hpp"
#include "hopnav/rl/risk.hpp"
#include "hopnav/rl/site_rules.hpp"
#include "hopnav/rl/train.hpp"
#include "hopnav/rl/value_maps.hpp"
#include "hopnav/dynamics/gravity_field.hpp"

namespace py = pybind11;

namespace hopnav::python {

py::dict rest_dict(const dynamics::RestPoint& r) {
  py::dict d;
  d["position"] = Eigen::Vector3d(r.position);
  d["surface"] = Eigen::Vector3d(r.surface);
  d["normal"] = Eigen::Vector3d(r.normal);
  d["facet"] = r.facet;
  return d;
}

dynamics::RestPoint rest_near(const dynamics::HopSimulator& sim, const py::object& point) {
  const auto p = point.cast<Eigen::Vector3d>();
  if (!p.allFinite()) throw InputError("start", "the point must be finite [m, body frame]");
  return sim.rest_point_near(p);
}

namespace {

/// The hop physics: the defaults, then `physics` — a record "key=value;..." (dynamics::describe's
/// format, any subset of keys) or a dict of the same keys.
dynamics::HopOptions hop_options_of(const py::object& physics, bool record_path) {
  std::string text = dynamics::describe(dynamics::HopOptions{});
  if (py::isinstance<py::dict>(physics)) {
    for (const auto& [k, v] : physics.cast<py::dict>()) text += ";" + py::str(k).cast<std::string>() + "=" + py::str(v).cast<std::string>();
  } else if (!physics.is_none()) {
    text += ";" + physics.cast<std::string>();
  }
  dynamics::HopOptions o = dynamics::parse_hop_options(text, "physics");
  o.record_path = record_path;
  return o;
}

py::dict hop_dict(const dynamics::HopResult& h) {
  py::dict d;
  d["outcome"] = std::string(dynamics::to_string(h.outcome));
  d["rest"] = rest_dict(h.rest);
  d["time_s"] = h.time_s;
  d["bounces"] = h.bounces;
  d["slide_m"] = h.slide_m;
  d["gm_scale"] = h.gm_scale;
  d["psi_deg"] = h.psi_deg;
  d["elevation_deg"] = h.elevation_deg;
  d["speed_m_s"] = h.speed_m_s;
  d["contacts"] = h.contacts;
  d["contact_facets"] = h.contact_facets;
  d["path"] = h.path;
  return d;
}

py::dict summary_dict(const rl::EvaluationSummary& s) {
  auto est = [](const rl::Estimate& e) { return py::make_tuple(e.value, e.lo, e.hi); };
  py::dict d;
  d["runs"] = s.runs;
  d["success"] = est(s.success);
  d["hazard"] = est(s.hazard);
  d["escape"] = est(s.escape);
  d["timeout"] = est(s.timeout);
  d["mean_time_h"] = est(s.mean_time_h);
  d["median_time_h"] = est(s.median_time_h);
  d["mean_hops"] = est(s.mean_hops);
  return d;
}

py::list sites_list(const std::vector<surface_features::Site>& sites) {
  py::list l;
  for (const auto& s : sites) l.append(py::make_tuple(Eigen::Vector3d(s.centre), s.radius_m));
  return l;
}

rl::HopCommand command_of(double psi_deg, double speed_m_s, int action) {
  rl::HopCommand c;
  c.psi_deg = psi_deg;
  c.speed_m_s = speed_m_s;
  c.action = action;
  return c;
}

py::tuple command_tuple(const rl::HopCommand& c) { return py::make_tuple(c.psi_deg, c.speed_m_s, c.action); }

py::dict grid_dict(const rl::ActionGrid& g) {
  py::dict d;
  d["headings"] = g.headings;
  d["speeds"] = g.speeds;
  d["v_min_m_s"] = g.v_min_m_s;
  d["v_max_m_s"] = g.v_max_m_s;
  return d;
}

/// One episode and what keeps it valid (the simulator, the scenario it points into).
struct EpisodeHandle {
  SimulatorHandle sim;
  std::shared_ptr<const rl::Scenario> scenario;
  std::unique_ptr<rl::Episode> episode;
};

rl::EvaluationOptions evaluation_options(std::uint64_t seed, double start_radius_m, bool validation, int max_hops) {
  rl::EvaluationOptions o;
  o.seed = seed;
  o.start_radius_m = start_radius_m;
  o.validation = validation;
  o.max_hops = max_hops;
  return o;
}

}  // namespace

void bind_simulation(py::module_& m) {
  py::class_<SimulatorHandle>(m, "Simulator", "The hop simulator of a body (rotating frame, Embree contacts, noisy bounces).")
      .def(py::init([](const BodyHandle& b, const py::object& physics, bool record_paths) {
             const dynamics::HopOptions o = hop_options_of(physics, record_paths);
             py::gil_scoped_release release;
             return SimulatorHandle{b.body->simulator(o), b.body};
           }),
           py::arg("body"), py::arg("physics") = py::none(), py::arg("record_paths") = false,
           "physics: None (the defaults, docs/physics.md), a record 'key=value;...' as sample and policy files carry, or a\n"
           "dict of its keys; record_paths: hops return their path (t [s], x, y, z [m]) rows.")
      .def_property_readonly("physics", [](const SimulatorHandle& s) { return dynamics::describe(s.sim->options()); })
      .def("rest_point", [](const SimulatorHandle& s, const py::object& p) { return rest_dict(rest_near(*s.sim, p)); }, py::arg("point"),
           "The rest state nearest a point [m] (snapped to the closest facet).")
      .def(
          "hop",
          [](const SimulatorHandle& s, const py::object& start, double psi_deg, double speed_m_s, std::uint64_t seed, std::uint64_t index) {
            const dynamics::RestPoint r = rest_near(*s.sim, start);
            dynamics::HopResult h;
            {
              py::gil_scoped_release release;
              h = s.sim->hop(r, psi_deg, speed_m_s, seed, index);
            }
            return hop_dict(h);
          },
          py::arg("start"), py::arg("psi_deg"), py::arg("speed_m_s"), py::arg("seed") = 1, py::arg("index") = 0,
          "One noisy hop from the rest state nearest `start` [m], heading psi [deg] in the launch frame, speed [m/s];\n"
          "randomness from the stream (seed, index). Returns outcome, rest (a rest point), time_s, bounces, contacts, ...")
      .def(
          "hop_batch",
          [](const SimulatorHandle& s, const Eigen::Ref<const Points3>& starts, const Eigen::Ref<const Eigen::VectorXd>& psi_deg,
             const Eigen::Ref<const Eigen::VectorXd>& speed_m_s, std::uint64_t seed, std::uint64_t first_index) {
            const Eigen::Index n = starts.rows();
            if (psi_deg.size() != n || speed_m_s.size() != n) throw InputError("hop_batch", "starts, psi_deg and speed_m_s need the same length");
            Points3 rest(n, 3);
            Eigen::VectorXd time(n);
            Eigen::VectorXi facet(n), bounces(n);
            Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> outcome(n);
            std::vector<Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>> paths(static_cast<std::size_t>(n));
            {
              py::gil_scoped_release release;
              tbb::parallel_for(Eigen::Index{0}, n, [&](Eigen::Index i) {
                const dynamics::RestPoint r = s.sim->rest_point_near(starts.row(i).transpose());
                dynamics::HopResult h = s.sim->hop(r, psi_deg(i), speed_m_s(i), seed, first_index + static_cast<std::uint64_t>(i));
                outcome(i) = static_cast<std::uint8_t>(h.outcome);
                rest.row(i) = h.rest.surface.transpose();
                facet(i) = h.rest.facet;
                time(i) = h.time_s;
                bounces(i) = h.bounces;
                paths[static_cast<std::size_t>(i)] = std::move(h.path);
              });
            }
            py::dict d;
            d["outcome"] = outcome;
            d["rest"] = rest;
            d["facet"] = facet;
            d["time_s"] = time;
            d["bounces"] = bounces;
            if (s.sim->options().record_path) d["paths"] = paths;
            return d;
          },
          py::arg("starts"), py::arg("psi_deg"), py::arg("speed_m_s"), py::arg("seed") = 1, py::arg("first_index") = 0,
          "Hop i from the rest state nearest starts[i] with (psi_deg[i], speed_m_s[i]) on the stream (seed, first_index + i),\n"
          "in parallel (the same for any thread count). Arrays: outcome (0 settled, 1 escaped, 2 timeout, 3 max_bounces),\n"
          "rest (n, 3) [m], facet, time_s, bounces; paths when the simulator records them.");

  py::class_<rl::Scenario, std::shared_ptr<rl::Scenario>>(m, "Scenario", "A scenario: start, goal and hazard balls [m], rewards, horizon.")
      .def(py::init([](const std::string& reference) { return std::make_shared<rl::Scenario>(rl::load_scenario(reference)); }), py::arg("reference"),
           "Reads 'FILE.toml:NAME' (or FILE when it holds one scenario); InputError naming the file otherwise.")
      .def_static("names", [](const std::string& file) { return rl::scenario_names(file); }, py::arg("file"))
      .def_readonly("name", &rl::Scenario::name)
      .def_readonly("description", &rl::Scenario::description)
      .def_readonly("file", &rl::Scenario::file)
      .def_readonly("start", &rl::Scenario::start, "[m, body frame]")
      .def_property_readonly("goals", [](const rl::Scenario& s) { return sites_list(s.goals); }, "[(centre [m], radius [m]), ...]")
      .def_property_readonly("hazards", [](const rl::Scenario& s) { return sites_list(s.hazards); }, "[(centre [m], radius [m]), ...]")
      .def_readonly("t_max_s", &rl::Scenario::t_max_s, "reward -t/t_max per hop [s]")
      .def_readonly("horizon_s", &rl::Scenario::horizon_s, "episode horizon [s]")
      .def_readonly("gamma", &rl::Scenario::gamma)
      .def_readonly("hazard_penalty", &rl::Scenario::hazard_penalty)
      .def_readonly("headings", &rl::Scenario::headings)
      .def_readonly("speeds", &rl::Scenario::speeds)
      .def_readonly("features", &rl::Scenario::features, "the feature spec")
      .def(
          "reward", [](const rl::Scenario& s, const std::string& event, double time_s) {
            for (const rl::HopEvent e : {rl::HopEvent::none, rl::HopEvent::goal, rl::HopEvent::hazard, rl::HopEvent::escape, rl::HopEvent::timeout}) {
              if (event == rl::to_string(e)) return rl::hop_reward(s, e, time_s);
            }
            throw InputError("reward", "unknown event '" + event + "' (none, goal, hazard, escape, timeout)");
          },
          py::arg("event"), py::arg("time_s"), "The MDP's reward of a hop of time_s [s] that ended in `event`.");

  py::class_<rl::PolicyFile, std::shared_ptr<rl::PolicyFile>>(m, "PolicyFile", "A trained policy file from `hopnav train` (read-only).")
      .def(py::init([](const std::string& path) { return std::make_shared<rl::PolicyFile>(rl::load_policy_file(path)); }), py::arg("path"))
      .def_readonly("scenario", &rl::PolicyFile::scenario)
      .def_readonly("features", &rl::PolicyFile::features)
      .def_readonly("feature_names", &rl::PolicyFile::feature_names)
      .def_readonly("hop_physics", &rl::PolicyFile::hop_physics)
      .def_readonly("body_physics", &rl::PolicyFile::body_physics)
      .def_readonly("theta", &rl::PolicyFile::theta, "F x A")
      .def_readonly("gamma", &rl::PolicyFile::gamma)
      .def_readonly("t_max_s", &rl::PolicyFile::t_max_s)
      .def_readonly("max_hazard", &rl::PolicyFile::max_hazard)
      .def_readonly("hazard_penalty", &rl::PolicyFile::hazard_penalty)
      .def_readonly("hazard_margin", &rl::PolicyFile::hazard_margin, "hazard growth of the chosen risk candidate's labels (fraction of the radius)")
      .def_readonly("risk_method", &rl::PolicyFile::risk_method)
      .def_readonly("risk_bound_met", &rl::PolicyFile::risk_bound_met)
      .def_readonly("risk_outcome", &rl::PolicyFile::risk_outcome, "'met', 'met by no arriving candidate' or 'not met'")
      .def_readonly("risk_test_runs", &rl::PolicyFile::risk_test_runs, "the test size the bound was kept with room for (0: none)")
      .def_readonly("risk_retrain_iterations", &rl::PolicyFile::risk_retrain_iterations,
                    "the risk search's retrains: warm-started, at most this many iterations (0: from scratch)")
      .def_readonly("risk_pooled_max", &rl::PolicyFile::risk_pooled_max,
                    "the upper 95 % bound the validation and confirmation runs pooled had to meet (1: none)")
      .def_property_readonly("risk_candidates", [](const rl::PolicyFile& p) {
        py::list out;
        for (const rl::RiskCandidate& c : p.risk_candidates) {
          py::dict d;
          d["hazard_penalty"] = c.hazard_penalty;
          d["method"] = c.method;
          d["margin"] = c.margin;
          d["base"] = c.base;
          d["runs"] = c.runs;
          d["hazard"] = c.hazard;
          d["hazard_upper_95"] = c.hazard_hi;
          d["success"] = c.success;
          d["mean_time_h"] = c.mean_time_h;
          d["confirmation_runs"] = c.confirm_runs;
          d["confirmation_hazard"] = c.confirm_hazard;
          d["confirmation_hazard_upper_95"] = c.confirm_hazard_hi;
          d["confirmation_success"] = c.confirm_success;
          out.append(d);
        }
        return out;
      })
      .def_property_readonly("grid", [](const rl::PolicyFile& p) { return grid_dict(p.grid); })
      .def_property_readonly("table", [](const rl::PolicyFile& p) {
        py::dict d;
        d["best_action"] = p.table.best_action;
        d["value"] = p.table.value;
        d["time_s"] = p.table.time_s;
        return d;
      }, "per facet: best_action, value, time_s [s]")
      .def_property_readonly("candidates", [](const rl::PolicyFile& p) {
        py::list l;
        for (const auto& c : p.candidates) {
          py::dict d;
          d["spec"] = c.spec;
          d["learner"] = c.learner;
          d["ridge"] = c.ridge;
          d["iterations"] = c.iterations;
          d["validation_runs"] = c.validation_runs;
          d["validation_success"] = c.validation_success;
          d["validation_success_lo"] = c.validation_success_lo;
          d["validation_mean_time_h"] = c.validation_mean_time_h;
          d["start_value"] = c.start_value;
          d["transitions"] = c.transitions;  // a screening round's subsample, or all (0 in files before 0.10)
          d["plateau_lo"] = c.plateau_lo;      // NaN: not plateau-checked
          d["neighbour_of"] = c.neighbour_of;  // >= 0: a plateau retrain of that candidate
          l.append(d);
        }
        return l;
      });

  py::class_<PolicyHandle>(m, "Policy", "A policy: the heuristic, random, or a trained one (greedy or QMDP).")
      .def_readonly("name", &PolicyHandle::name)
      .def_property_readonly("grid", [](const PolicyHandle& p) { return grid_dict(p.grid); })
      .def_property_readonly("uses_belief", [](const PolicyHandle& p) { return p.policy->uses_belief(); })
      .def(
          "act",
          [](const PolicyHandle& p, const SimulatorHandle& s, const py::object& point, std::uint64_t seed, std::uint64_t stream) {
            const dynamics::RestPoint r = rest_near(*s.sim, point);
            core::Rng rng(seed, stream);
            py::gil_scoped_release release;
            return p.policy->act(r, rng);
          },
          py::arg("simulator"), py::arg("point"), py::arg("seed") = 0, py::arg("stream") = 0,
          "(psi_deg, speed_m_s, action) at the rest state nearest `point` [m]; action -1 for a continuous command.");
  py::class_<rl::HopCommand>(m, "HopCommand")
      .def_readonly("psi_deg", &rl::HopCommand::psi_deg)
      .def_readonly("speed_m_s", &rl::HopCommand::speed_m_s)
      .def_readonly("action", &rl::HopCommand::action)
      .def("__iter__", [](const rl::HopCommand& c) { return py::iter(command_tuple(c)); });

  m.def(
      "open_policy",
      [](const BodyHandle& b, const rl::Scenario& scenario, const std::string& policy, const py::object& simulator, bool qmdp) {
        if (policy == "heuristic" || policy == "random") {
          if (qmdp) throw InputError("qmdp", "needs a trained policy");
          SimulatorHandle s = simulator.is_none() ? SimulatorHandle{b.body->simulator(), b.body} : simulator.cast<SimulatorHandle>();
          std::shared_ptr<const rl::Policy> p = rl::make_baseline_policy(policy, s.sim, *b.body, scenario);
          const rl::ActionGrid grid = rl::default_action_grid(b.body->data(), scenario.headings, scenario.speeds);
          return py::make_tuple(PolicyHandle{p, policy, grid, s.sim}, s);
        }
        const rl::PolicyFile trained = rl::load_trained_policy(policy, *b.body, scenario);
        const dynamics::HopOptions physics = dynamics::parse_hop_options(trained.hop_physics, policy);
        if (!simulator.is_none() && dynamics::describe(simulator.cast<SimulatorHandle>().sim->options()) != dynamics::describe(physics)) {
          throw InputError(policy, "was trained with other hop physics than the simulator given (" + trained.hop_physics + ")");
        }
        SimulatorHandle s = simulator.is_none() ? SimulatorHandle{b.body->simulator(physics), b.body} : simulator.cast<SimulatorHandle>();
        std::shared_ptr<const rl::Policy> p = rl::make_trained_policy(trained, policy, b.body, qmdp);
        return py::make_tuple(PolicyHandle{p, qmdp ? "qmdp" : "learned", trained.grid, s.sim}, s);
      },
      py::arg("body"), py::arg("scenario"), py::arg("policy"), py::arg("simulator") = py::none(), py::arg("qmdp") = false,
      "(Policy, Simulator) as `hopnav evaluate --policy` opens them: 'heuristic', 'random' or a policy file (checked against\n"
      "the body and scenario, flown with the hop physics it was trained on; qmdp=True: QMDP on a particle belief).");

  py::class_<EpisodeHandle>(m, "Episode",
                            "Episode r of evaluate's seed, hop by hop: the same start, hop streams and policy draws as `hopnav evaluate`.")
      .def(py::init([](const SimulatorHandle& s, const rl::Scenario& scenario, std::uint64_t seed, std::uint64_t episode, double start_radius_m,
                       bool validation, int max_hops, const py::object& start) {
             auto sc = std::make_shared<const rl::Scenario>(scenario);
             const rl::EvaluationOptions o = evaluation_options(seed, start_radius_m, validation, max_hops);
             const dynamics::RestPoint r = start.is_none() ? rl::EpisodeStarts(*s.sim, *sc, o).start(episode) : rest_near(*s.sim, start);
             return EpisodeHandle{s, sc, std::make_unique<rl::Episode>(*s.sim, *sc, o, r, episode)};
           }),
           py::arg("simulator"), py::arg("scenario"), py::arg("seed") = 1, py::arg("episode") = 0, py::arg("start_radius_m") = 0.0,
           py::arg("validation") = false, py::arg("max_hops") = rl::EvaluationOptions{}.max_hops, py::arg("start") = py::none())
      .def(
          "step",
          [](EpisodeHandle& e, double psi_deg, double speed_m_s, int action) {
            rl::EpisodeStep s;
            {
              py::gil_scoped_release release;
              s = e.episode->step(command_of(psi_deg, speed_m_s, action));
            }
            py::dict d;
            d["event"] = std::string(rl::to_string(s.event));
            d["reward"] = s.reward;
            d["terminated"] = s.terminated();
            d["truncated"] = s.truncated();
            d["hop"] = hop_dict(s.hop);
            return d;
          },
          py::arg("psi_deg"), py::arg("speed_m_s"), py::arg("action") = -1,
          "Flies (psi [deg], speed [m/s]) from the current rest state: event (none, goal, hazard, escape, timeout), the MDP\n"
          "reward, terminated (goal, hazard, escape), truncated (horizon or hop cap), and the hop.")
      .def(
          "act",
          [](EpisodeHandle& e, const PolicyHandle& p) {
            py::gil_scoped_release release;
            return e.episode->act(*p.policy);
          },
          py::arg("policy"), "The policy's command at the current rest state, with the episode's own policy stream (as evaluate).")
      .def_property_readonly("rest", [](const EpisodeHandle& e) { return rest_dict(e.episode->rest()); })
      .def_property_readonly("time_s", [](const EpisodeHandle& e) { return e.episode->time_s(); })
      .def_property_readonly("hops", [](const EpisodeHandle& e) { return e.episode->hops(); })
      .def_property_readonly("over", [](const EpisodeHandle& e) { return e.episode->over(); })
      .def_property_readonly("event", [](const EpisodeHandle& e) { return std::string(rl::to_string(e.episode->event())); });

  m.def(
      "evaluate",
      [](const SimulatorHandle& s, const rl::Scenario& scenario, const PolicyHandle& p, int runs, std::uint64_t seed, double start_radius_m,
         double localization_sigma_m, const std::optional<Eigen::VectorXd>& localization_map, int belief_particles, double cvar_alpha,
         bool validation) {
        rl::EvaluationOptions o = evaluation_options(seed, start_radius_m, validation, rl::EvaluationOptions{}.max_hops);
        o.runs = runs;
        o.localization_sigma_m = localization_sigma_m;
        if (localization_map) o.localization_sigma_facet_m = *localization_map;
        o.belief_particles = belief_particles;
        rl::Episodes e;
        rl::EvaluationSummary sum;
        rl::RiskSummary risk;
        {
          py::gil_scoped_release release;
          e = rl::run_episodes(*s.sim, scenario, *p.policy, o);
          sum = rl::summarize(e);
          risk = rl::summarize_risk(e, sum, scenario.horizon_s, cvar_alpha);
        }
        py::dict d;
        d["event"] = e.event;
        d["time_s"] = e.time_s;
        d["hops"] = e.hops;
        d["summary"] = summary_dict(sum);
        py::dict r;
        r["hazard"] = risk.hazard;
        r["hazard_upper_95"] = risk.hazard_hi;
        r["time_to_goal_mean_h"] = risk.mean_time_h;
        r["cvar_alpha"] = risk.alpha;
        r["time_to_goal_cvar_h"] = risk.cvar_time_h;
        d["risk"] = r;
        return d;
      },
      py::arg("simulator"), py::arg("scenario"), py::arg("policy"), py::arg("runs") = 1000, py::arg("seed") = 1, py::arg("start_radius_m") = 0.0,
      py::arg("localization_sigma_m") = 0.0, py::arg("localization_map") = py::none(), py::arg("belief_particles") = 32,
      py::arg("cvar_alpha") = 0.1, py::arg("validation") = false,
      "`hopnav evaluate`'s episodes: arrays event (1 goal, 2 hazard, 3 escape, 4 timeout), time_s [s], hops, the summary\n"
      "(each rate and time as (value, lo, hi), 95 % intervals; times in hours) and the risk figures (hazard and its upper 95 %\n"
      "bound, mean and CVaR_alpha of the time to goal with failures at the horizon [h]). localization_map: sigma per facet [m]\n"
      "(read_localization_map's array) instead of one localization_sigma_m. Episode r is Episode(seed=seed, episode=r).");

  m.def(
      "sample",
      [](const BodyHandle& b, const std::string& out, std::int64_t n, std::uint64_t seed, std::int64_t chunk, double flat_bias_deg, int headings,
         int speeds, const py::object& physics, bool resume, const std::vector<std::shared_ptr<rl::Scenario>>& focus, double focus_share,
         const std::string& focus_sites) {
        const dynamics::HopOptions o = hop_options_of(physics, false);
        std::vector<rl::Scenario> scenarios;
        for (const auto& s : focus) {
          rl::check_scenario_body(*s, b.body->parameters().source_file);
          scenarios.push_back(*s);
        }
        if (n < 1 || chunk < 1) throw InputError("sample", "n and chunk must be positive");
        const rl::FocusSites sites = rl::parse_focus_sites(focus_sites);
        py::gil_scoped_release release;
        const auto sim = b.body->simulator(o);
        const rl::ActionGrid grid = rl::default_action_grid(b.body->data(), headings, speeds);
        rl::SampleOptions so;
        so.count = n;
        so.seed = seed;
        so.chunk = chunk;
        so.flat_bias_deg = flat_bias_deg;
        so.regions = rl::focus_regions(b.body->mesh(), scenarios, focus_share, sites);
        rl::run_sampling(*sim, b.body->data(), grid, so, out, resume, rl::sample_attributes(*b.body, b.body->path().string(), *sim));
      },
      py::arg("body"), py::arg("out"), py::arg("n"), py::arg("seed") = 1, py::arg("chunk") = 4096, py::arg("flat_bias_deg") = 0.0,
      py::arg("headings") = 8, py::arg("speeds") = 10, py::arg("physics") = py::none(), py::arg("resume") = false,
      py::arg("focus") = std::vector<std::shared_ptr<rl::Scenario>>(), py::arg("focus_share") = 0.125,
      py::arg("focus_sites") = "starts+goals",
      "`hopnav sample`: n hops from area-uniform starts and uniform grid actions into a sample file (chunks saved as they\n"
      "finish; resume=True keeps those of an interrupted run). Sample i is a pure function of (seed, i). focus: Scenarios\n"
      "(checked against the body); focus_share of the hops start within 3 goal radii of each one's start and goal\n"
      "(focus_sites \"starts+goals\"; \"starts\": 0.11's rule), the rest area-uniform (`hopnav sample --focus`, rl::focus_regions).");

  m.def(
      "train",
      [](const BodyHandle& b, const std::string& samples, const rl::Scenario& scenario, const std::string& out, const std::vector<std::string>& features,
         const std::vector<double>& ridges, const std::vector<std::string>& learners, int validation_runs, std::uint64_t validation_seed,
         double max_hazard, int max_iterations, bool plain_fqi, const std::vector<std::string>& kernel_features) {
        rl::TrainOptions o;
        o.kernel_specs = kernel_features;
        o.max_iterations = max_iterations;
        o.plain_fqi = plain_fqi;
        o.feature_specs = features;
        o.ridges = ridges;
        o.learners = learners;
        o.validation_runs = validation_runs;
        o.validation_seed = validation_seed;
        o.max_hazard = max_hazard;
        py::gil_scoped_release release;
        const rl::PolicyFile p = rl::train_policy(b.body, samples, scenario, o);
        rl::save_policy_file(out, p);
      },
      py::arg("body"), py::arg("samples"), py::arg("scenario"), py::arg("out"), py::arg("features") = std::vector<std::string>{},
      py::arg("ridges") = std::vector<double>{}, py::arg("learners") = std::vector<std::string>{}, py::arg("validation_runs") = 200,
      py::arg("validation_seed") = 1, py::arg("max_hazard") = -1.0, py::arg("max_iterations") = 0, py::arg("plain_fqi") = false,
      py::arg("kernel_features") = std::vector<std::string>{},
      "`hopnav train`: fitted Q-iteration with selection by validation rollouts; writes the policy file `out` atomically\n"
      "(open it with PolicyFile). Empty lists take the scenario's candidates; max_hazard < 0 the scenario's bound.");

  m.def(
      "default_action_grid",
      [](const BodyHandle& b, int headings, int speeds) { return grid_dict(rl::default_action_grid(b.body->data(), headings, speeds)); },
      py::arg("body"), py::arg("headings") = 8, py::arg("speeds") = 10,
      "The action grid `hopnav sample` uses: headings x speeds, speeds from 5 % to 80 % of the body's mean surface escape speed.");
  m.def(
      "grid_command",
      [](const py::dict& grid, int action) {
        rl::ActionGrid g;
        g.headings = grid["headings"].cast<int>();
        g.speeds = grid["speeds"].cast<int>();
        g.v_min_m_s = grid["v_min_m_s"].cast<double>();
        g.v_max_m_s = grid["v_max_m_s"].cast<double>();
        if (action < 0 || action >= g.size()) throw InputError("action", std::to_string(action) + " is outside the grid's 0.." + std::to_string(g.size() - 1));
        return rl::grid_command(g, action);
      },
      py::arg("grid"), py::arg("action"), "The command (psi_deg, speed_m_s, action) of grid action a = heading + headings x speed index.");
  m.def(
      "place_scenarios",
      [](const BodyHandle& b) {
        std::vector<std::shared_ptr<rl::Scenario>> out;
        for (rl::Scenario& sc : rl::place_scenarios(*b.body)) out.push_back(std::make_shared<rl::Scenario>(std::move(sc)));
        return out;
      },
      py::arg("body"), "The demo's three scenarios (flat, hazard, uphill) placed on the body by its rule (docs/learning.md).");
  m.def(
      "scenarios_toml",
      [](const std::vector<std::shared_ptr<rl::Scenario>>& scenarios, const std::string& shape, const std::string& comment) {
        std::vector<rl::Scenario> s;
        for (const auto& p : scenarios) s.push_back(*p);
        return rl::scenarios_toml(s, shape, comment);
      },
      py::arg("scenarios"), py::arg("shape") = "", py::arg("comment") = "",
      "A scenario file's text (what Scenario reads) holding `scenarios` with the first one's settings.");

  // Timers of the C++ calls the Python benchmark (bench/python_bench.py) compares the module with,
  // measured in C++ so that no Python runs inside the timed region.
  m.def(
      "_bench_gravity",
      [](const BodyHandle& b, const Eigen::Ref<const Points3>& points, int repeats) {
        std::vector<double> seconds;
        py::gil_scoped_release release;
        Eigen::VectorXd u;
        Points3 g;
        for (int k = 0; k < repeats; ++k) {
          const auto t0 = std::chrono::steady_clock::now();
          dynamics::field_batch(b.body->field(), points, u, g);
          seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        return seconds;
      },
      py::arg("body"), py::arg("points"), py::arg("repeats"));
  m.def(
      "_bench_episodes",
      [](const SimulatorHandle& s, const rl::Scenario& scenario, std::uint64_t seed, int episodes, double psi_deg, double speed_m_s) {
        long hops = 0;
        double seconds = 0.0;
        {
          py::gil_scoped_release release;
          const rl::EvaluationOptions o = evaluation_options(seed, 0.0, false, rl::EvaluationOptions{}.max_hops);
          const rl::EpisodeStarts starts(*s.sim, scenario, o);
          const auto t0 = std::chrono::steady_clock::now();
          for (int r = 0; r < episodes; ++r) {
            rl::Episode e(*s.sim, scenario, o, starts.start(static_cast<std::uint64_t>(r)), static_cast<std::uint64_t>(r));
            while (!e.over()) (void)e.step(command_of(psi_deg, speed_m_s, -1));
            hops += e.hops();
          }
          seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
        return py::make_tuple(seconds, hops);
      },
      py::arg("simulator"), py::arg("scenario"), py::arg("seed"), py::arg("episodes"), py::arg("psi_deg"), py::arg("speed_m_s"));
  m.def(
      "read_localization_map",
      [](const std::string& path, const BodyHandle& b, double default_sigma_m) {
        return rl::read_localization_map(path, b.body->mesh().num_faces(), default_sigma_m);
      },
      py::arg("path"), py::arg("body"), py::arg("default_sigma_m"),
      "A per-facet sigma map [m] from a CSV facet,sigma_m (`evaluate --localization-map`; unlisted facets: default_sigma_m).");
  m.def(
      "sample_info",
      [](const std::string& path) {
        const rl::SampleFileInfo info = rl::read_sample_info(path);
        py::dict d;
        d["grid"] = grid_dict(info.grid);
        d["seed"] = info.seed;
        d["count"] = info.count;
        d["body_digest"] = info.body_digest;
        d["body_physics"] = info.body_physics;
        d["hop_physics"] = info.hop_physics;
        return d;
      },
      py::arg("path"),
      "How a sample file was made: grid, seed, count, body digest and physics, and hop_physics — the record\n"
      "`evaluate --samples` flies (pass it to Simulator(body, physics=...)).");
  m.def(
      "calibrate_time_map",
      [](const BodyHandle& b, const SimulatorHandle& s, const rl::Scenario& scenario, const std::string& policy, int facets, int runs,
         std::uint64_t seed) {
        const rl::PolicyFile trained = rl::load_trained_policy(policy, *b.body, scenario);
        rl::TimeCalibrationOptions o;
        o.facets = facets;
        o.runs = runs;
        o.seed = seed;
        rl::TimeCalibration t;
        {
          py::gil_scoped_release release;
          t = rl::calibrate_time_map(*s.sim, scenario, trained, rl::policy_feature_map(trained, policy, b.body), b.body->mesh(), o);
        }
        py::dict d;
        d["facet"] = t.facet;
        d["predicted_s"] = t.predicted_s;
        d["measured_s"] = t.measured_s;
        d["measured_se_s"] = t.measured_se_s;
        d["median_relative_error"] = t.median_relative_error;
        d["pooled_relative_error"] = t.pooled_relative_error;
        return d;
      },
      py::arg("body"), py::arg("simulator"), py::arg("scenario"), py::arg("policy"), py::arg("facets") = 20, py::arg("runs") = 25,
      py::arg("seed") = 1,
      "`evaluate --time-calibration`: a trained policy's time map [s] against rollouts from facets drawn by area (per facet\n"
      "predicted and measured, and the median and pooled relative errors).");
}

}  // namespace hopnav::python
