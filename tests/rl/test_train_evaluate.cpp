#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>

#include <fstream>
#include <limits>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/rl/evaluate.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/reachability.hpp"
#include "hopnav/surface_features/body.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::rl;

TEST(Evaluation, EpisodesAreIdenticalForOneAndTwoThreads) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q8_768f.obj");
  surface_features::BodyParameters physics;
  physics.density_kg_m3 = 1900.0;
  physics.G = dynamics::kGravitationalConstant;
  physics.period_s = 12.1324 * 3600.0;  // about +z
  surface_features::SurfaceData data;
  data.mesh = mesh::load_mesh(path).mesh;
  const auto body = surface_features::Body::create(physics, std::move(data));
  dynamics::HopOptions hop;
  hop.max_time_s = 3600.0;
  Scenario s;
  s.start = Eigen::Vector3d(-125.7, 32.5, 94.8);
  s.goals = {{Eigen::Vector3d(0.6, 2.9, 123.1), 25.0}};
  s.hazards = {{Eigen::Vector3d(-48.7, 14.0, 117.0), 20.0}};
  s.horizon_s = 6 * 3600.0;
  ActionGrid grid;
  grid.v_min_m_s = 0.01;
  grid.v_max_m_s = 0.12;
  EvaluationOptions o;
  o.runs = 12;
  o.seed = 99;
  auto run = [&](int threads, const Policy& policy) {
    const tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    return run_episodes(*body->simulator(hop), s, policy, o);
  };
  const auto sim = body->simulator(hop);
  const RandomPolicy random(grid);
  HeuristicOptions h;
  h.v_max_m_s = grid.v_max_m_s;
  const HeuristicPolicy heuristic(sim, {sim->rest_point_near(s.goals[0].centre).surface}, h);
  for (const Policy* p : {static_cast<const Policy*>(&random), static_cast<const Policy*>(&heuristic)}) {
    const Episodes a = run(1, *p), b = run(2, *p);
    EXPECT_EQ(a.event, b.event) << p->name();
    EXPECT_EQ(a.time_s, b.time_s) << p->name();
    EXPECT_EQ(a.hops, b.hops) << p->name();
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      EXPECT_NE(a.event(i), static_cast<std::uint8_t>(HopEvent::none));
      EXPECT_LE(a.time_s(i), s.horizon_s);
      EXPECT_GE(a.hops(i), 1);
    }
  }
  // Another seed gives other episodes (the streams really depend on it).
  EvaluationOptions other = o;
  other.seed = 100;
  const Episodes x = run_episodes(*sim, s, random, o), y = run_episodes(*sim, s, random, other);
  EXPECT_NE(x.time_s, y.time_s);
  // Flown in chunks (the risk search's early-stopped validation), episodes are those of one run,
  // from the start and from random starts near it.
  for (const double radius : {0.0, 30.0}) {
    EvaluationOptions whole = o, part = o;
    whole.start_radius_m = part.start_radius_m = radius;
    const Episodes all = run_episodes(*sim, s, random, whole);
    part.runs = 5;
    const Episodes head = run_episodes(*sim, s, random, part);
    part.first_run = 5;
    part.runs = o.runs - 5;
    const Episodes rest = run_episodes(*sim, s, random, part);
    EXPECT_EQ(all.time_s.head(5), head.time_s) << radius;
    EXPECT_EQ(all.event.head(5), head.event) << radius;
    EXPECT_EQ(all.time_s.tail(o.runs - 5), rest.time_s) << radius;
    EXPECT_EQ(all.event.tail(o.runs - 5), rest.event) << radius;
  }
  EvaluationOptions negative = o;
  negative.first_run = -1;
  EXPECT_THROW(run_episodes(*sim, s, random, negative), InputError);
  // Recorded states (the time model's data): one per decision, episodes in order; the first of
  // each is its start and has the whole episode ahead, the rest less; listed starts are used.
  EvaluationOptions rec = o;
  rec.record_states = true;
  rec.starts = Points3(2, 3);
  rec.starts.row(0) = s.start.transpose();
  rec.starts.row(1) = Eigen::RowVector3d(-100.0, 60.0, 90.0);
  const Episodes with = run_episodes(*sim, s, random, rec);
  ASSERT_EQ(with.states.rows(), with.hops.sum());
  Eigen::Index row = 0;
  for (Eigen::Index r = 0; r < with.rows(); ++r) {
    const Eigen::Vector3d listed = sim->rest_point_near(rec.starts.row(r % 2).transpose()).surface;
    EXPECT_LT((with.states.row(row).transpose() - listed).norm(), 1e-9) << "episode " << r;
    EXPECT_DOUBLE_EQ(with.remaining_s(row), with.time_s(r));
    for (int k = 1; k < with.hops(r); ++k) EXPECT_LT(with.remaining_s(row + k), with.remaining_s(row + k - 1));
    row += with.hops(r);
  }
  rec.start_radius_m = 10.0;
  EXPECT_THROW(run_episodes(*sim, s, random, rec), InputError);
  // A start inside the goal is refused.
  Scenario bad = s;
  bad.start = s.goals[0].centre;
  EXPECT_THROW(run_episodes(*sim, bad, random, o), InputError);
}

TEST(PolicyFile, RoundTripAndCorruption) {
  const hopnav::test::TempDir dir;
  PolicyFile p;
  p.scenario = "flat";
  p.scenario_file = "s.toml";
  p.body_digest = "abc";
  p.body_physics = "density 1900 kg/m3";
  p.hop_physics = dynamics::describe(dynamics::HopOptions{});
  p.samples_file = "x.h5";
  p.features = "geodesic-sites";
  p.feature_names = {"constant", "a", "b"};
  p.sites = {{Eigen::Vector3d(1, 2, 3), 4.0}};
  p.sample_seed = 42;
  p.transitions = 1000;
  p.grid.headings = 2;
  p.grid.speeds = 2;
  p.grid.v_min_m_s = 0.01;
  p.grid.v_max_m_s = 0.1;
  p.t_max_s = 100.0;
  p.theta = Eigen::MatrixXd::Random(3, 4);
  p.time_theta = Eigen::MatrixXd::Random(3, 4);
  p.horizon_s = 500.0;
  p.start_time_s = 42.0;
  p.time_model = "rollouts";
  {
    Points3 anchors(3, 3);
    anchors << 0, 0, 0, 10, 0, 0, 0, 10, 0;
    p.time_correction = fit_time_correction(anchors, Eigen::Vector3d(30.0, -20.0, 5.0), 8.0, 2.0);
  }
  p.fqi.method = FqiOptions::Method::lspi;
  p.history = {{1, 0.5, 0.2, 0.25, 0.01}, {2, 0.01, 0.19, 0.24, 0.01}};
  p.start_value = {0.3, 0.31};
  p.converged = true;
  p.snapshot_iterations = {0, 1};
  p.snapshots = {Eigen::MatrixXd::Zero(3, 4), Eigen::MatrixXd::Random(3, 4)};
  p.candidates = {{"geodesic-sites", 3, 2, 0.19, 0.24}, {"slope", 2, 5, 0.3, 0.35}};
  p.candidates[1].transitions = 1234;
  p.candidates[0].plateau_lo = 0.75;
  p.candidates[1].neighbour_of = 0;  // a plateau retrain of the first
  p.table.best_action = Eigen::VectorXi::LinSpaced(5, 0, 3);
  p.table.value = Eigen::VectorXd::LinSpaced(5, 0.0, 1.0);
  p.table.time_s = Eigen::VectorXd::LinSpaced(5, 10.0, 50.0);
  // Risk candidates from two bases (since 0.15: the search may go on from the other family's best).
  p.risk_candidates = {{1.0, "retrain", 2000, 0.02, 0.03, 0.97, 5.0, 0.0}, {4.0, "critic", 250, 0.05, 0.08, 0.9, 7.0, 0.0}};
  p.risk_candidates[0].base = risk_base_name("geodesic-sites", "plain", 0.01);
  p.risk_candidates[1].base = risk_base_name("geodesic-kernel:64", "kernel", 0.1);
  p.risk_test_runs = 2000;  // room for a test (since 0.16)
  p.risk_pooled_max = demonstrable_rate(0.01, 2000);
  p.risk_retrain_iterations = 25;  // warm-started retrains (since 0.17)
  const auto file = dir.path() / "p.h5";
  save_policy_file(file, p);
  const PolicyFile q = load_policy_file(file);
  ASSERT_EQ(q.risk_candidates.size(), 2u);
  EXPECT_EQ(q.risk_candidates[0].base, "geodesic-sites plain ridge 0.01");
  EXPECT_EQ(q.risk_candidates[1].base, "geodesic-kernel:64 kernel ridge 0.1");
  EXPECT_EQ(q.risk_candidates[1].method, "critic");
  EXPECT_EQ(q.risk_candidates[1].runs, 250);
  EXPECT_EQ(q.risk_test_runs, 2000);
  EXPECT_EQ(q.risk_pooled_max, p.risk_pooled_max);
  EXPECT_EQ(q.risk_retrain_iterations, 25);
  {
    // A file before 0.15 names no base: its candidates were all made from the policy's own.
    PolicyFile old = p;
    for (RiskCandidate& c : old.risk_candidates) c.base.clear();
    const auto older = dir.path() / "older.h5";
    save_policy_file(older, old);
    const PolicyFile o = load_policy_file(older);
    ASSERT_EQ(o.risk_candidates.size(), 2u);
    EXPECT_TRUE(o.risk_candidates[0].base.empty() && o.risk_candidates[1].base.empty());
  }
  {
    // A pooled bound above 1 is refused.
    const auto bad = dir.path() / "pooled_above_1.h5";
    std::filesystem::copy_file(file, bad);
    core::H5File(bad, core::H5File::Mode::readwrite).set_attribute("/", "risk_pooled_max", 1.5);
    try {
      (void)load_policy_file(bad);
      ADD_FAILURE() << "pooled_above_1: read without an error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("risk_pooled_max"), std::string::npos) << e.what();
    }
  }
  {
    // A negative retrain cap is refused (since 0.17).
    const auto bad = dir.path() / "negative_retrain_cap.h5";
    std::filesystem::copy_file(file, bad);
    core::H5File(bad, core::H5File::Mode::readwrite).set_attribute("/", "risk_retrain_iterations", std::int64_t{-1});
    try {
      (void)load_policy_file(bad);
      ADD_FAILURE() << "negative_retrain_cap: read without an error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("risk_retrain_iterations"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(q.theta, p.theta);
  EXPECT_EQ(q.time_theta, p.time_theta);
  EXPECT_EQ(q.horizon_s, 500.0);
  EXPECT_EQ(q.start_time_s, 42.0);
  EXPECT_EQ(q.time_model, "rollouts");
  EXPECT_EQ(q.time_correction.points, p.time_correction.points);
  EXPECT_EQ(q.time_correction.sum_s, p.time_correction.sum_s);
  EXPECT_EQ(q.time_correction.count, p.time_correction.count);
  EXPECT_EQ(q.time_correction.bandwidth_m, 8.0);
  EXPECT_EQ(q.time_correction.shrinkage, 2.0);
  {
    // The corrected time map: the model clamped, the correction added, clamped again.
    Eigen::MatrixXd phi(2, 3);
    phi << 1, 0, 0, 1, 0, 0;
    Eigen::MatrixXd model = Eigen::MatrixXd::Zero(3, 4);
    model.row(0).setConstant(497.0);
    Points3 at(2, 3);
    at << 0, 0, 0, 1000, 0, 0;
    const Eigen::VectorXd t = expected_time(phi, model, Eigen::Vector2i(0, 1), 500.0, at, q.time_correction);
    EXPECT_EQ(t(0), 500.0);  // 497 + 5.9 s, clamped at the horizon
    EXPECT_EQ(t(1), 497.0);  // far from every anchor: no correction
  }
  EXPECT_EQ(q.fqi.method, FqiOptions::Method::lspi);
  EXPECT_EQ(q.table.time_s, p.table.time_s);
  EXPECT_EQ(q.feature_names, p.feature_names);
  EXPECT_EQ(q.sample_seed, 42u);
  EXPECT_EQ(q.body_physics, p.body_physics);
  EXPECT_EQ(q.hop_physics, p.hop_physics);
  EXPECT_EQ(q.grid.size(), 4);
  ASSERT_EQ(q.history.size(), 2u);
  EXPECT_DOUBLE_EQ(q.history[1].holdout_residual, 0.24);
  EXPECT_EQ(q.start_value, p.start_value);
  EXPECT_EQ(q.snapshot_iterations, p.snapshot_iterations);
  ASSERT_EQ(q.snapshots.size(), 2u);
  EXPECT_EQ(q.snapshots[1], p.snapshots[1]);
  ASSERT_EQ(q.candidates.size(), 2u);
  EXPECT_EQ(q.candidates[1].spec, "slope");
  EXPECT_EQ(q.candidates[0].transitions, 0);
  EXPECT_EQ(q.candidates[1].transitions, 1234);
  EXPECT_EQ(q.candidates[0].plateau_lo, 0.75);
  EXPECT_TRUE(std::isnan(q.candidates[1].plateau_lo));
  EXPECT_EQ(q.candidates[0].neighbour_of, -1);
  EXPECT_EQ(q.candidates[1].neighbour_of, 0);
  EXPECT_EQ(q.table.best_action, p.table.best_action);
  EXPECT_EQ(q.sites[0].centre, p.sites[0].centre);
  // The plateau check's attributes, corrupted one way at a time: InputErrors naming the file.
  auto corrupt = [&](const char* what, const std::vector<double>& plateau, const std::vector<double>& neighbour) {
    const auto bad = dir.path() / (std::string(what) + ".h5");
    std::filesystem::copy_file(file, bad);
    {
      core::H5File h(bad, core::H5File::Mode::readwrite);
      h.set_attribute("/selection", "plateau_lo", plateau);
      h.set_attribute("/selection", "neighbour_of", neighbour);
    }
    try {
      (void)load_policy_file(bad);
      ADD_FAILURE() << what << ": read without an error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
    }
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  corrupt("plateau_above_1", {2.0, nan}, {-1, 0});
  corrupt("neighbour_ahead", {0.5, nan}, {-1, 5});
  corrupt("neighbour_of_itself", {0.5, nan}, {-1, 1});
  corrupt("short", {0.5}, {-1, 0});
  corrupt("retrain_with_a_plateau", {0.5, 0.5}, {-1, 0});
  {
    // One base for two risk candidates.
    const auto bad = dir.path() / "bases_short.h5";
    std::filesystem::copy_file(file, bad);
    core::H5File(bad, core::H5File::Mode::readwrite).set_attribute("/risk", "bases", std::string("geodesic-sites plain ridge 0.01"));
    try {
      (void)load_policy_file(bad);
      ADD_FAILURE() << "bases_short: read without an error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("/risk bases"), std::string::npos) << e.what();
    }
  }
  // Not a policy file, a truncated one, a missing one: InputErrors naming the file.
  std::ofstream(dir.path() / "junk.h5") << "not hdf5";
  EXPECT_THROW(load_policy_file(dir.path() / "junk.h5"), InputError);
  EXPECT_THROW(load_policy_file(dir.path() / "none.h5"), InputError);
  const auto size = std::filesystem::file_size(file);
  std::filesystem::copy_file(file, dir.path() / "cut.h5");
  std::filesystem::resize_file(dir.path() / "cut.h5", size / 2);
  EXPECT_THROW(load_policy_file(dir.path() / "cut.h5"), InputError);
}

TEST(Reachability, FastestChainOfObservedHops) {
  // Facets 0..5 along a line, x = 10·facet: hops 0→1 (100 s), 1→2 (100 s), 2→goal (100 s), and a
  // slow shortcut 0→goal (1000 s); 3→4 is never reached; a hazard hop from 1 is no edge.
  struct Hop {
    int from, to;
    double time;
    bool hazard = false;
  };
  const std::vector<Hop> hops = {{0, 1, 100.0}, {1, 2, 100.0}, {2, 5, 100.0}, {0, 5, 1000.0}, {3, 4, 1.0}, {1, 5, 1.0, true}};
  HopSamples s;
  s.resize(static_cast<Eigen::Index>(hops.size()), 1);
  s.contact_offsets.assign(hops.size() + 1, 0);
  for (std::size_t i = 0; i < hops.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    s.start.row(r) = Eigen::RowVector3d(10.0 * hops[i].from, 0.0, 0.0);
    s.end.row(r) = Eigen::RowVector3d(10.0 * hops[i].to, 0.0, 0.0);
    s.start_facet(r) = hops[i].from;
    s.end_facet(r) = hops[i].to;
    s.action(r) = 0;
    s.bounces(r) = 0;
    s.psi_deg(r) = 0.0;
    s.speed_m_s(r) = 0.1;
    s.time_s(r) = hops[i].time;
    s.outcome(r) = 0;
    s.slide_m(r) = 0.0;
    s.contact_offsets[i + 1] = s.contact_offsets[i];
  }
  // The hazard hop touches the hazard ball around x = 15 (its one contact).
  s.contacts.resize(1, 3);
  s.contacts.row(0) = Eigen::RowVector3d(15.0, 0.0, 0.0);
  s.contact_offsets.back() = 1;
  Scenario sc;
  sc.name = "line";
  sc.start = Eigen::Vector3d::Zero();
  sc.goals = {{Eigen::Vector3d(50.0, 0.0, 0.0), 2.0}};
  sc.hazards = {{Eigen::Vector3d(15.0, 0.0, 0.0), 1.0}};
  const Reachability r = observed_reachability(s, sc, 6);
  ASSERT_TRUE(r.reachable);
  EXPECT_DOUBLE_EQ(r.time_s, 300.0);
  EXPECT_EQ(r.hops, 3);
  // Without the 2→goal link only the slow shortcut is left; without both, nothing.
  HopSamples cut = s;
  cut.end_facet(2) = 3;
  cut.end.row(2) = Eigen::RowVector3d(30.0, 0.0, 0.0);
  const Reachability slow = observed_reachability(cut, sc, 6);
  ASSERT_TRUE(slow.reachable);
  EXPECT_DOUBLE_EQ(slow.time_s, 1000.0);
  cut.end.row(3) = Eigen::RowVector3d(40.0, 0.0, 0.0);
  cut.end_facet(3) = 4;
  const Reachability none = observed_reachability(cut, sc, 6);
  EXPECT_FALSE(none.reachable);
  EXPECT_GE(none.facets_reached, 3);
  EXPECT_THROW(observed_reachability(s, sc, 3), InputError);
}
