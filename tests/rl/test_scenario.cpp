#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "hopnav/core/error.hpp"
#include "hopnav/rl/evaluate.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/rl/site_rules.hpp"
#include "hopnav/rl/transitions.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::rl;

namespace {

std::filesystem::path write(const hopnav::test::TempDir& dir, const std::string& name, const std::string& text) {
  const auto p = dir.path() / name;
  std::ofstream(p) << text;
  return p;
}

const char* kTwo = R"(shape = "body.obj"
[defaults]
t_max_hours = 4
features = "geodesic-sites"
[defaults.fqi]
tolerance = 1e-5
[scenarios.a]
start_m = [1, 2, 3]
goals = [{ centre_m = [10, 0, 0], radius_m = 5 }]
[scenarios.b]
start_m = [0, 0, 1]
goals = [{ centre_m = [0, 10, 0], radius_m = 2.5 }]
hazards = [{ centre_m = [0, 5, 0], radius_m = 1 }]
gamma = 0.9
ridge_candidates = [0.5, 2]
plain_candidate = false
min_speed_fraction = 0.3
time_ridge = 0.002
lspi_candidate = true
kernel_candidate = false
kernel_features = "geodesic-kernel:8"
lspi_ridge = 0.05
[scenarios.b.fqi]
init = "zero"
cross_fit = false
average_last = 7
)";

}  // namespace

TEST(Scenario, ShippedItokawaFileHasItsFiveScenarios) {
  const std::string file = std::string(HOPNAV_SOURCE_DIR) + "/scenarios/itokawa.toml";
  EXPECT_EQ(scenario_names(file), (std::vector<std::string>{"flat", "hazard", "risk", "risk_half_ring", "uphill"}));  // sorted by name
  for (const char* name : {"flat", "hazard", "uphill", "risk", "risk_half_ring"}) {
    const Scenario s = load_scenario(file + ":" + std::string(name));
    EXPECT_EQ(s.shape, "itokawa_gaskell64q_49152f.ply");
    EXPECT_EQ(s.goals.size(), 1u);
    EXPECT_DOUBLE_EQ(s.t_max_s, 8 * 3600.0);
    EXPECT_DOUBLE_EQ(s.horizon_s, 24 * 3600.0);
    EXPECT_DOUBLE_EQ(s.gamma, 0.99);
    EXPECT_EQ(s.headings * s.speeds, 80);
    EXPECT_FALSE(s.feature_candidates.empty());
    const std::string n = name;
    EXPECT_EQ(s.hazards.size(), n == "hazard" ? 1u : n == "risk" ? 6u : n == "risk_half_ring" ? 5u : 0u);
    EXPECT_EQ(s.max_hazard, 0.0);  // risk-neutral unless train is given --max-hazard
  }
  // The risk scenarios' rule: hazards of the goal's radius whose rims lie about one goal radius
  // from the goal's (centres 3 goal radii from it in the tangent plane, snapped to the surface),
  // 45° apart about the direction to the start: the half ring within ±90° of it, risk's six
  // within ±112.5° (cos 112.5° = −0.38), so that the way round opens behind the goal.
  for (const char* name : {"risk", "risk_half_ring"}) {
    const Scenario r = load_scenario(file + ":" + std::string(name));
    const double rg = r.goals[0].radius_m;
    const Eigen::Vector3d to_start = (r.start - r.goals[0].centre).normalized();
    const double widest = std::string(name) == "risk" ? -0.45 : -0.1;
    for (const auto& h : r.hazards) {
      EXPECT_EQ(h.radius_m, rg);
      const double d = (h.centre - r.goals[0].centre).norm();
      EXPECT_GE(d, 2.9 * rg);
      EXPECT_LE(d, 3.4 * rg);
      EXPECT_GE((h.centre - r.goals[0].centre).normalized().dot(to_start), widest) << name;
    }
  }
}

TEST(Scenario, DefaultsAndOverrides) {
  const hopnav::test::TempDir dir;
  const auto file = write(dir, "two.toml", kTwo).string();
  const Scenario a = load_scenario(file + ":a");
  EXPECT_EQ(a.start, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(a.t_max_s, 4 * 3600.0);
  EXPECT_DOUBLE_EQ(a.fqi.tolerance, 1e-5);
  EXPECT_TRUE(a.fqi.goal_radial_init);
  EXPECT_EQ(a.features, "geodesic-sites");
  const Scenario b = load_scenario(file + ":b");
  EXPECT_DOUBLE_EQ(b.gamma, 0.9);
  EXPECT_FALSE(b.fqi.goal_radial_init);
  EXPECT_DOUBLE_EQ(b.fqi.tolerance, 1e-5);  // from [defaults.fqi], kept beside the scenario's own fqi keys
  EXPECT_EQ(b.ridge_candidates, (std::vector<double>{0.5, 2.0}));
  EXPECT_FALSE(b.plain_candidate);
  EXPECT_DOUBLE_EQ(b.min_speed_fraction, 0.3);
  EXPECT_DOUBLE_EQ(b.time_ridge, 0.002);
  EXPECT_TRUE(b.lspi_candidate);
  EXPECT_FALSE(b.kernel_candidate);  // the default is true (since 0.7)
  EXPECT_EQ(b.kernel_features, (std::vector<std::string>{"geodesic-kernel:8"}));
  EXPECT_DOUBLE_EQ(b.lspi_ridge, 0.05);
  EXPECT_FALSE(b.fqi.cross_fit);
  EXPECT_TRUE(b.fqi.standardize);
  EXPECT_EQ(b.fqi.average_last, 7);
  // The defaults: the robust learner, three ridges, the plain candidate, a relative minimum speed.
  EXPECT_EQ(a.ridge_candidates, (std::vector<double>{1e-2, 3e-2, 1e-1}));
  EXPECT_TRUE(a.plain_candidate && a.fqi.standardize && a.fqi.pooled_shrinkage && a.fqi.cross_fit);
  EXPECT_DOUBLE_EQ(a.min_speed_fraction, 0.2);
  EXPECT_DOUBLE_EQ(a.time_ridge, 1e-3);
  EXPECT_FALSE(a.lspi_candidate);
  EXPECT_DOUBLE_EQ(a.min_speed_m_s, 0.0);
  ASSERT_EQ(b.sites().size(), 2u);
  EXPECT_DOUBLE_EQ(b.sites()[1].radius_m, 1.0);
  EXPECT_THROW(check_scenario_body(b, "/x/other.obj"), InputError);
  EXPECT_NO_THROW(check_scenario_body(b, "/x/body.obj"));
}

TEST(Scenario, AWrittenFileReadsBackWithItsRiskSettings) {
  // scenarios_toml (the demo's scenarios.toml) writes the risk search's settings too, so that a
  // user can follow train's advice in that file.
  Scenario a;
  a.name = "a";
  a.start = Eigen::Vector3d(1, 2, 3);
  a.goals = {{Eigen::Vector3d(10, 0, 0), 5.0}};
  a.hazards = {{Eigen::Vector3d(5, 0, 0), 1.5}};
  a.max_hazard = 0.02;
  a.hazard_penalty = 1.5;
  a.hazard_penalties = {1.0, 3.0, 9.0};
  a.hazard_margins = {0.0, 0.25};
  a.risk_validation_runs = 500;
  a.risk_test_runs = 700;
  a.risk_healthy_success = 0.8;
  a.risk_bisections = 3;
  a.risk_retrain_iterations = 7;
  a.kernel_features = {"geodesic-kernel:64"};
  a.selection_transitions = 5000;
  a.selection_plateau = 2.0;
  // A second scenario with risk settings of its own: written as its overrides.
  Scenario c = a;
  c.name = "c";
  c.max_hazard = 0.0;
  c.hazard_penalties = {2.0, 4.0};
  c.risk_validation_runs = 800;
  c.risk_test_runs = 0;
  c.risk_retrain_iterations = 0;
  const hopnav::test::TempDir dir;
  const auto file = write(dir, "written.toml", scenarios_toml({a, c}, "body.obj", "a test")).string();
  const Scenario b = load_scenario(file + ":a");
  EXPECT_EQ(b.start, a.start);
  EXPECT_DOUBLE_EQ(b.max_hazard, 0.02);
  EXPECT_DOUBLE_EQ(b.hazard_penalty, 1.5);
  EXPECT_EQ(b.hazard_penalties, a.hazard_penalties);
  EXPECT_EQ(b.hazard_margins, a.hazard_margins);
  EXPECT_EQ(b.risk_validation_runs, 500);
  EXPECT_EQ(b.risk_test_runs, 700);
  EXPECT_DOUBLE_EQ(b.risk_healthy_success, 0.8);
  EXPECT_EQ(b.risk_bisections, 3);
  EXPECT_EQ(b.risk_retrain_iterations, 7);
  EXPECT_EQ(b.kernel_features, a.kernel_features);
  EXPECT_EQ(b.selection_transitions, 5000);
  EXPECT_DOUBLE_EQ(b.selection_plateau, 2.0);
  const Scenario d = load_scenario(file + ":c");
  EXPECT_DOUBLE_EQ(d.max_hazard, 0.0);
  EXPECT_EQ(d.hazard_penalties, c.hazard_penalties);
  EXPECT_EQ(d.risk_validation_runs, 800);
  EXPECT_EQ(d.risk_test_runs, 0);
  EXPECT_EQ(d.hazard_margins, a.hazard_margins);  // as the defaults
  EXPECT_EQ(d.risk_bisections, 3);
  EXPECT_EQ(d.risk_retrain_iterations, 0);
}

TEST(Scenario, BadFilesNameTheFileAndTheProblem) {
  const hopnav::test::TempDir dir;
  auto message = [&](const std::string& text, const std::string& ref_suffix) {
    const auto file = write(dir, "bad.toml", text).string();
    try {
      load_scenario(file + ref_suffix);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.toml"), std::string::npos) << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << "no error for " << text;
    return std::string();
  };
  EXPECT_NE(message(kTwo, "").find("several scenarios"), std::string::npos);
  EXPECT_NE(message(kTwo, ":c").find("no scenario 'c'"), std::string::npos);
  EXPECT_NE(message("[scenarios.a]\nstart_m = [1, 2\n", "").find("line"), std::string::npos);
  EXPECT_NE(message("[scenarios.a]\nstart_m = [1,2,3]\ngoals = [{ centre_m = [0,0,0], radius_m = 1 }]\nspeed = 3\n", "").find("unknown key"),
            std::string::npos);
  EXPECT_NE(message("[scenarios.a]\ngoals = [{ centre_m = [0,0,0], radius_m = 1 }]\n", "").find("start_m"), std::string::npos);
  EXPECT_NE(message("[scenarios.a]\nstart_m = [1,2,3]\ngoals = [{ centre_m = [0,0,0], radius_m = -1 }]\n", "").find("positive"), std::string::npos);
  EXPECT_NE(message("[scenarios.a]\nstart_m = [1,2,3]\n", "").find("goal"), std::string::npos);
  EXPECT_NE(message("[scenarios.a]\nstart_m = [1,2,3]\ngoals = [{ centre_m = [0,0,0], radius_m = 1 }]\ngamma = 1.5\n", "").find("gamma"),
            std::string::npos);
  EXPECT_NE(message("[scenarios.a]\nstart_m = [1,2,3]\ngoals = [{ centre_m = [0,0,0], radius_m = 1 }]\n[scenarios.a.fqi]\ninit = \"smart\"\n", "")
                .find("init"),
            std::string::npos);
  const std::string ok = "[scenarios.a]\nstart_m = [1,2,3]\ngoals = [{ centre_m = [0,0,0], radius_m = 1 }]\n";
  EXPECT_NE(message(ok + "ridge_candidates = []\n", "").find("ridge_candidates"), std::string::npos);
  EXPECT_NE(message(ok + "ridge_candidates = [0.1, -1]\n", "").find("negative"), std::string::npos);
  EXPECT_NE(message(ok + "min_speed_fraction = 1.5\n", "").find("min_speed_fraction"), std::string::npos);
  EXPECT_NE(message(ok + "plain_candidate = 3\n", "").find("true or false"), std::string::npos);
  EXPECT_NE(message(ok + "time_ridge = -1\n", "").find("time_ridge"), std::string::npos);
  EXPECT_NE(message(ok + "lspi_tolerance = 2\n", "").find("lspi_tolerance"), std::string::npos);
  EXPECT_NE(message(ok + "selection_plateau = 0.5\n", "").find("selection_plateau"), std::string::npos);
  EXPECT_EQ(load_scenario(write(dir, "plateau.toml", ok + "selection_plateau = 0\n").string()).selection_plateau, 0.0);
  EXPECT_NE(message(ok + "hazard_margins = [0, 11]\n", "").find("hazard_margins"), std::string::npos);
  EXPECT_NE(message(ok + "hazard_margins = [-0.5]\n", "").find("hazard_margins"), std::string::npos);
  EXPECT_EQ(load_scenario(write(dir, "margins.toml", ok + "hazard_margins = [0, 0.25]\n").string()).hazard_margins, (std::vector<double>{0.0, 0.25}));
  EXPECT_NE(message(ok + "risk_healthy_success = 1.5\n", "").find("risk_healthy_success"), std::string::npos);
  EXPECT_NE(message(ok + "risk_bisections = -1\n", "").find("risk_bisections"), std::string::npos);
  EXPECT_NE(message(ok + "risk_retrain_iterations = -2\n", "").find("risk_retrain_iterations"), std::string::npos);
  const Scenario search = load_scenario(write(dir, "search.toml", ok + "risk_healthy_success = 0.5\nrisk_bisections = 0\n").string());
  EXPECT_EQ(search.risk_healthy_success, 0.5);
  EXPECT_EQ(search.risk_bisections, 0);
  EXPECT_EQ(load_scenario(write(dir, "kernels.toml", ok + "kernel_features = [\"geodesic-kernel:8\", \"geodesic-kernel:16:2\"]\n").string()).kernel_features,
            (std::vector<std::string>{"geodesic-kernel:8", "geodesic-kernel:16:2"}));
  EXPECT_NE(message(ok + "kernel_features = []\n", "").find("kernel_features"), std::string::npos);
  EXPECT_EQ(load_scenario(write(dir, "default_kernels.toml", ok).string()).kernel_features,
            (std::vector<std::string>{"geodesic-kernel:256", "geodesic-kernel:512:4"}));
  EXPECT_EQ(load_scenario(write(dir, "default.toml", ok).string()).hazard_margins, (std::vector<double>{0.0, 0.5}));
  EXPECT_NE(message(ok + "[scenarios.a.fqi]\ncross_fit = \"yes\"\n", "").find("fqi.cross_fit"), std::string::npos);
  EXPECT_THROW(load_scenario((dir.path() / "missing.toml").string() + ":a"), InputError);
}

TEST(Transitions, LabelsGoalsHazardsEscapesAndCosts) {
  Scenario s;
  s.goals = {{Eigen::Vector3d(100, 0, 0), 10.0}};
  s.hazards = {{Eigen::Vector3d(50, 0, 0), 5.0}};
  s.t_max_s = 1000.0;
  HopSamples h;
  h.resize(6, 0);
  h.start.setZero();
  h.start.row(5) << 101, 0, 0;  // starts in the goal: dropped
  h.end.row(0) << 95, 0, 0;     // goal
  h.end.row(1) << 30, 0, 0;     // on its way
  h.end.row(2) << 95, 0, 0;     // goal, but a bounce touched the hazard
  h.end.row(3) << 52, 0, 0;     // rests in the hazard
  h.end.row(4) << 1e4, 0, 0;    // escaped
  h.end.row(5) << 0, 0, 0;
  h.time_s << 100, 200, 300, 400, 500, 600;
  h.action << 0, 1, 2, 3, 4, 5;
  h.outcome << 0, 0, 0, 0, 1, 0;
  h.contact_offsets = {0, 0, 1, 2, 2, 2, 2};
  h.contacts.resize(2, 3);
  h.contacts << 10, 0, 0, 49, 1, 0;
  const Transitions t = label_transitions(h, s);
  ASSERT_EQ(t.rows(), 5);
  EXPECT_EQ(t.event(0), static_cast<std::uint8_t>(HopEvent::goal));
  EXPECT_DOUBLE_EQ(t.reward(0), 1.0 - 0.1);
  EXPECT_EQ(t.event(1), static_cast<std::uint8_t>(HopEvent::none));
  EXPECT_DOUBLE_EQ(t.reward(1), -0.2);
  EXPECT_EQ(t.next.row(1), h.end.row(1));
  EXPECT_EQ(t.event(2), static_cast<std::uint8_t>(HopEvent::hazard));
  EXPECT_DOUBLE_EQ(t.reward(2), -1.3);
  EXPECT_EQ(t.event(3), static_cast<std::uint8_t>(HopEvent::hazard));
  EXPECT_EQ(t.event(4), static_cast<std::uint8_t>(HopEvent::escape));
  EXPECT_DOUBLE_EQ(t.reward(4), -1.5);
  EXPECT_EQ(t.sample, (std::vector<std::int64_t>{0, 1, 2, 3, 4}));
  const Eigen::VectorXd v = goal_radial_value(t.start, s, 20.0);
  EXPECT_NEAR(v(0), std::exp(-90.0 / 20.0), 1e-12);
}

TEST(Evaluation, SummaryIntervals) {
  Episodes e;
  e.event.resize(10);
  e.time_s.resize(10);
  e.hops.resize(10);
  for (int i = 0; i < 10; ++i) {
    e.event(i) = static_cast<std::uint8_t>(i < 8 ? HopEvent::goal : i == 8 ? HopEvent::hazard : HopEvent::timeout);
    e.time_s(i) = 3600.0 * (i + 1);
    e.hops(i) = 2;
  }
  const EvaluationSummary s = summarize(e);
  EXPECT_EQ(s.runs, 10);
  EXPECT_DOUBLE_EQ(s.success.value, 0.8);
  // Wilson 95 % for 8 / 10: [0.4902, 0.9433].
  EXPECT_NEAR(s.success.lo, 0.4902, 1e-4);
  EXPECT_NEAR(s.success.hi, 0.9433, 1e-4);
  EXPECT_DOUBLE_EQ(s.hazard.value, 0.1);
  EXPECT_DOUBLE_EQ(s.timeout.value, 0.1);
  EXPECT_DOUBLE_EQ(s.escape.value, 0.0);
  EXPECT_DOUBLE_EQ(s.mean_time_h.value, 4.5);  // successes only: 1..8 h
  EXPECT_DOUBLE_EQ(s.median_time_h.value, 4.5);
  EXPECT_LE(s.median_time_h.lo, 4.5);
  EXPECT_GE(s.median_time_h.hi, 4.5);
  EXPECT_DOUBLE_EQ(s.mean_hops.value, 2.0);
  // With 3 successes no pair of order statistics covers 95 %: NaN bounds, not [min, max].
  Episodes few = e;
  few.event.head(5).setConstant(static_cast<std::uint8_t>(HopEvent::hazard));
  const EvaluationSummary f = summarize(few);
  EXPECT_DOUBLE_EQ(f.median_time_h.value, 7.0);  // successes at 6, 7 and 8 h
  EXPECT_TRUE(std::isnan(f.median_time_h.lo));
  EXPECT_TRUE(std::isnan(f.median_time_h.hi));
  // 100 successes at 1..100 h: the interval is x(40), x(61) (1-based), i.e. 40 h and 61 h.
  Episodes many;
  many.event = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>::Constant(100, static_cast<std::uint8_t>(HopEvent::goal));
  many.time_s = Eigen::VectorXd::LinSpaced(100, 3600.0, 360000.0);
  many.hops = Eigen::VectorXi::Constant(100, 1);
  const EvaluationSummary m = summarize(many);
  EXPECT_DOUBLE_EQ(m.median_time_h.value, 50.5);
  EXPECT_DOUBLE_EQ(m.median_time_h.lo, 40.0);
  EXPECT_DOUBLE_EQ(m.median_time_h.hi, 61.0);
}
