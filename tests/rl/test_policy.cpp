#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/rl/policy.hpp"
#include "hop_options.hpp"
#include "mesh_builders.hpp"

using namespace hopnav;
using namespace hopnav::rl;

namespace {

using hopnav::test::noiseless;
using hopnav::test::plate;

using hopnav::test::PointMass;

}  // namespace

TEST(Heuristic, FlatPlateUniformGravityLandsOnTheGoal) {
  const mesh::TriMesh ground = plate(2000.0);
  const dynamics::UniformGravity field(Eigen::Vector3d(0, 0, -1e-4));
  const auto sim = std::make_shared<const dynamics::HopSimulator>(ground, field, dynamics::Rotation{}, noiseless());
  const dynamics::RestPoint start = sim->rest_point_near(Eigen::Vector3d(3.0, -2.0, 0.0));
  const Eigen::Vector3d goals[] = {{50.0, 10.0, 0.0}, {-20.0, -80.0, 0.0}, {3.5, -2.0, 0.0}, {-300.0, 250.0, 0.0}};
  for (const Eigen::Vector3d& goal : goals) {
    HeuristicOptions o;
    o.v_max_m_s = 10.0;
    o.cap_at_escape = false;  // U = g·x of uniform gravity is no escape potential
    const HeuristicPolicy policy(sim, {goal}, o);
    core::Rng rng(1);
    const HopCommand cmd = policy.act(start, rng);
    const dynamics::HopResult r = sim->hop(start, cmd.psi_deg, cmd.speed_m_s, 1, 0);
    ASSERT_GE(r.contacts.rows(), 1);
    const double miss = (r.contacts.row(0).transpose() - goal).norm();
    EXPECT_LE(miss, 0.01) << "goal " << goal.transpose() << " speed " << cmd.speed_m_s;
  }
}

TEST(Heuristic, GeometryOnATiltedNormalAndCaps) {
  // Normal tilted 30° toward +x under gravity −z: the launch direction lies in the vertical
  // plane through the goal (+y), 45° from the normal.
  const Eigen::Vector3d n(std::sin(std::numbers::pi / 6), 0.0, std::cos(std::numbers::pi / 6));
  const HeuristicHop h = heuristic_hop(Eigen::Vector3d::Zero(), n, Eigen::Vector3d(0, 0, -1e-4), Eigen::Vector3d(0, 40, 0), 45.0, 1.0);
  EXPECT_NEAR(h.direction.x(), 0.0, 1e-12);  // in the plane x = 0
  EXPECT_GT(h.direction.y(), 0.0);           // toward the goal
  EXPECT_NEAR(std::acos(h.direction.dot(n)), std::numbers::pi / 4, 1e-9);
  EXPECT_TRUE(h.reachable);
  // The same goal with a speed cap below the needed speed: capped and flagged.
  const HeuristicHop capped = heuristic_hop(Eigen::Vector3d::Zero(), n, Eigen::Vector3d(0, 0, -1e-4), Eigen::Vector3d(0, 40, 0), 45.0, 1e-3);
  EXPECT_DOUBLE_EQ(capped.speed_m_s, 1e-3);
  EXPECT_FALSE(capped.reachable);
  // A goal far above the launch cone cannot be reached at this elevation: the cap is flown.
  const HeuristicHop up = heuristic_hop(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, -1e-4),
                                        Eigen::Vector3d(10, 0, 50), 45.0, 0.05);
  EXPECT_FALSE(up.reachable);
  EXPECT_DOUBLE_EQ(up.speed_m_s, 0.05);
}

TEST(Policies, RandomIsUniformOverTheGridAndReproducible) {
  ActionGrid grid;
  grid.v_min_m_s = 0.01;
  grid.v_max_m_s = 0.1;
  const RandomPolicy policy(grid);
  std::vector<int> counts(static_cast<std::size_t>(grid.size()), 0);
  core::Rng a(5, 2), b(5, 2);
  for (int i = 0; i < 80000; ++i) {
    const HopCommand c = policy.act({}, a);
    EXPECT_EQ(c.action, policy.act({}, b).action);
    ++counts[static_cast<std::size_t>(c.action)];
    EXPECT_DOUBLE_EQ(c.speed_m_s, grid.speed_m_s(c.action));
  }
  for (const int c : counts) EXPECT_NEAR(c, 1000, 150);
}

TEST(Heuristic, CapsAtTheEscapeSpeedOfThePlannedDirectionOnAFastRotator) {
  // A 100 m sphere (GM 0.56 m³/s², surface escape √(2GM/R) = 0.106 m/s) spinning in 3 h (ω R =
  // 0.058 m/s at the equator). The goal is on the far side, so the planned speed is far above
  // escape; the isotropic cap √(2 U_eff) lets a prograde hop escape, the direction's own cap
  // (with its 3σ speed margin) does not, and the noisy hops flown at the command come back down.
  mesh::TriMesh sphere = mesh::geodesic_sphere(8);
  sphere.vertices *= 100.0;
  const double gm = 0.5592;
  const PointMass field(gm);
  const dynamics::Rotation rot = dynamics::Rotation::from_period(3.0 * 3600.0);
  dynamics::HopOptions options;
  options.max_time_s = 4.0 * 3600.0;
  options.gm_sigma_rel = 0.0;
  const auto sim = std::make_shared<const dynamics::HopSimulator>(sphere, field, rot, options);
  const dynamics::RestPoint start = sim->rest_point_near(Eigen::Vector3d(100.0, 0.0, 0.0));
  const Eigen::Vector3d goal = sim->rest_point_near(Eigen::Vector3d(-30.0, 95.0, 0.0)).surface;  // prograde (+y at +x for ω along +z)
  HeuristicOptions o;
  o.v_max_m_s = 0.3;
  const HeuristicPolicy policy(sim, {goal}, o);
  core::Rng rng(1);
  const HopCommand cmd = policy.act(start, rng);
  double u = 0.0;
  Eigen::Vector3d g;
  field.potential_acceleration(start.position, u, g);
  const double isotropic = std::sqrt(2.0 * (u + rot.centrifugal_potential(start.position)));
  EXPECT_LT(cmd.speed_m_s, isotropic / (1.0 + 3.0 * options.sigma_speed_rel));
  // The old cap, flown noise-free in the same direction, escapes or stays aloft to the cap.
  const auto lost = [&](double v) {
    const dynamics::HopOutcome out = sim->fly(start, sim->launch_velocity(start, cmd.psi_deg, options.elevation_deg, v), 0, 0).outcome;
    return out == dynamics::HopOutcome::escaped || out == dynamics::HopOutcome::timeout;
  };
  EXPECT_TRUE(lost(isotropic));
  // The cap is the boundary itself (a cap, not a collapse): the command with its 3σ margin comes
  // back down, one bisection step (v_max / 2^12) more does not.
  const double margin = 1.0 + o.margin_sigma * options.sigma_speed_rel, step = o.v_max_m_s / std::ldexp(1.0, o.bisection_steps);
  EXPECT_FALSE(lost(cmd.speed_m_s * margin));
  EXPECT_TRUE(lost((cmd.speed_m_s + step) * margin));
  int escaped = 0, timeout = 0;
  for (int k = 0; k < 40; ++k) {
    const dynamics::HopOutcome out = sim->hop(start, cmd.psi_deg, cmd.speed_m_s, 7, static_cast<std::uint64_t>(k)).outcome;
    escaped += out == dynamics::HopOutcome::escaped;
    timeout += out == dynamics::HopOutcome::timeout;
  }
  EXPECT_LE(escaped, 1) << cmd.speed_m_s << " " << isotropic << " timeouts " << timeout;
}

// The time maps' surface-local correction (rl/time_correction.hpp): a kernel average of
// residuals, shrunk toward 0 where few lie.
TEST(TimeCorrection, OneResidualIsShrunkByItsPseudoSamplesAndVanishesBeyondThreeWidths) {
  Points3 p(1, 3);
  p << 10.0, 0.0, 0.0;
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(1, 400.0);
  Points3 q(3, 3);
  q << 10.0, 0.0, 0.0,  // on the anchor: weight 1
      12.0, 0.0, 0.0,   // one width away: weight e^{-1/2}
      16.1, 0.0, 0.0;   // beyond 3 widths: none
  for (const double k : {0.0, 3.0}) {
    const Eigen::VectorXd c = time_correction_at(fit_time_correction(p, r, 2.0, k), q);
    EXPECT_NEAR(c(0), 400.0 / (1.0 + k), 1e-9);
    const double w = std::exp(-0.5);
    EXPECT_NEAR(c(1), 400.0 * w / (w + k), 1e-9);
    EXPECT_EQ(c(2), 0.0);
  }
  EXPECT_EQ(time_correction_at(TimeCorrection{}, q), Eigen::VectorXd::Zero(3));
  EXPECT_THROW(fit_time_correction(p, r, 0.0, 1.0), Error);
  EXPECT_THROW(fit_time_correction(p, r, 1.0, -1.0), Error);
  EXPECT_THROW(fit_time_correction(p, Eigen::VectorXd::Zero(2), 1.0, 1.0), Error);
}

TEST(TimeCorrection, RecoversASmoothResidualFromNoisySamplesOnASphere) {
  // 20,000 rest points on a sphere of 100 m, residual = 1 h · sin(x / 30 m) plus noise of 1 h
  // (single rollouts are that noisy): the correction must find the smooth part.
  core::Rng rng(7, 0);
  const Eigen::Index n = 20000;
  Points3 p(n, 3);
  Eigen::VectorXd r(n);
  auto truth = [](const Eigen::Vector3d& x) { return 3600.0 * std::sin(x(0) / 30.0); };
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Vector3d x(rng.normal(), rng.normal(), rng.normal());
    x = 100.0 * x.normalized();
    p.row(i) = x.transpose();
    r(i) = truth(x) + 3600.0 * rng.normal();
  }
  const TimeCorrection c = fit_time_correction(p, r, 8.0, 1.0);
  EXPECT_EQ(c.count.sum(), static_cast<double>(n));  // pooled, none lost
  EXPECT_NEAR(c.sum_s.sum(), r.sum(), 1e-6 * r.cwiseAbs().sum());
  EXPECT_LT(c.points.rows(), n / 2);  // pooled per cell of 4 m: ~7,900 cells on this sphere
  Points3 q(300, 3);
  Eigen::VectorXd want(300);
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    Eigen::Vector3d x(rng.normal(), rng.normal(), rng.normal());
    x = 100.0 * x.normalized();
    q.row(i) = x.transpose();
    want(i) = truth(x);
  }
  const double rms = std::sqrt((time_correction_at(c, q) - want).squaredNorm() / 300.0);
  const double spread = std::sqrt(want.squaredNorm() / 300.0);  // the error of no correction
  EXPECT_LT(rms, 0.25 * spread) << "RMS error " << rms << " s against " << spread << " s uncorrected";
}
