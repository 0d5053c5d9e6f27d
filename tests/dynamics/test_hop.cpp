#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <numbers>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/mesh/surface_sampling.hpp"
#include "hopnav/raycast/scene.hpp"
#include "itokawa_q32.hpp"
#include "hop_options.hpp"
#include "mesh_builders.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::dynamics;

namespace {

using hopnav::test::noiseless;
using hopnav::test::plate;

/// Area-weighted random points on the surface.
std::vector<Eigen::Vector3d> surface_points(const mesh::TriMesh& m, int count, std::uint64_t seed) {
  const Points3 p = mesh::sample_surface(m, count, seed).points;
  std::vector<Eigen::Vector3d> out;
  for (Eigen::Index i = 0; i < p.rows(); ++i) out.emplace_back(p.row(i).transpose());
  return out;
}

}  // namespace

TEST(Hop, FlatPlateFirstContactIsTheParabola) {
  const mesh::TriMesh ground = plate(5000.0);
  const double g = 1e-4;
  const UniformGravity field(Eigen::Vector3d(0, 0, -g));
  HopOptions o = noiseless();
  o.restitution_normal_min = o.restitution_normal_max = 1.0;
  o.restitution_tangent_min = o.restitution_tangent_max = 1.0;
  o.max_bounces = 1;
  const HopSimulator sim(ground, field, Rotation{}, o);
  const RestPoint start = sim.rest_point_near(Eigen::Vector3d(0, 0, 0));
  EXPECT_NEAR(start.position(2), o.launch_height_m, 1e-15);
  const double speed = 0.1;
  const HopResult r = sim.hop(start, 0.0, speed, 1, 0);
  ASSERT_EQ(r.bounces, 1);
  // z(t) = h + vz t − g t²/2 = 0, range vx t (ψ = 0 is +x with no rotation).
  const double vz = speed * std::cos(std::numbers::pi / 4), vx = speed * std::sin(std::numbers::pi / 4);
  const double t = (vz + std::sqrt(vz * vz + 2 * g * o.launch_height_m)) / g;
  EXPECT_NEAR(r.contact_times[0] / t, 1.0, 1e-6);
  EXPECT_NEAR(r.contacts(0, 0) / (vx * t), 1.0, 1e-6);
  EXPECT_NEAR(r.contacts(0, 1), 0.0, 1e-9);
  EXPECT_EQ(r.contacts(0, 2), 0.0);
  EXPECT_EQ(r.outcome, HopOutcome::max_bounces);  // its own outcome, not "settled"
}

TEST(Hop, EscapeAndTimeout) {
  mesh::TriMesh ball = mesh::geodesic_sphere(12);
  ball.vertices *= 100.0;
  const PolyhedralGravity field(ball, 2000.0);
  const double escape = std::sqrt(2.0 * field.gm() / 100.0);
  const HopSimulator sim(ball, field, Rotation{}, noiseless());
  const RestPoint top = sim.rest_point_near(Eigen::Vector3d(0, 0, 100));
  const HopResult fast = sim.fly(top, 3.0 * escape * top.normal, 1, 0);
  EXPECT_EQ(fast.outcome, HopOutcome::escaped);
  EXPECT_EQ(fast.bounces, 0);
  EXPECT_GT((fast.rest.position - sim.centre()).norm(), sim.escape_radius());
  HopOptions brief = noiseless();
  brief.max_time_s = 1.0;
  const HopSimulator short_sim(ball, field, Rotation{}, brief);
  const HopResult cut = short_sim.hop(top, 0.0, 0.5 * escape, 1, 0);
  EXPECT_EQ(cut.outcome, HopOutcome::timeout);
  EXPECT_NEAR(cut.time_s, 1.0, 1e-12);
  const HopResult slow = sim.hop(top, 0.0, 0.3 * escape, 1, 0);
  EXPECT_EQ(slow.outcome, HopOutcome::settled);
  EXPECT_GT(slow.bounces, 0);
}

TEST(Hop, LaunchFrameReference) {
  mesh::TriMesh ball = mesh::geodesic_sphere(16);
  ball.vertices *= 100.0;
  const UniformGravity none(Eigen::Vector3d::Zero());
  const HopSimulator sim(ball, none, Rotation::from_period(3600.0), noiseless());
  // On the equator at +x, the spin axis (+z) lies in the tangent plane: e1 = +z ("north").
  const LaunchFrame eq = sim.launch_frame(sim.rest_point_near(Eigen::Vector3d(100, 0, 0)));
  EXPECT_GT(eq.normal(0), 0.99);
  EXPECT_GT(eq.e1(2), 0.99);
  EXPECT_NEAR(eq.e2.dot(eq.normal.cross(eq.e1)), 1.0, 1e-12);
  // At the pole the spin axis projects to nothing: the fallback is +x.
  const LaunchFrame pole = sim.launch_frame(sim.rest_point_near(Eigen::Vector3d(0, 0, 100)));
  EXPECT_GT(pole.e1(0), 0.99);
  // Launch velocity: 45° from the normal, heading ψ = 90° along e2.
  const RestPoint p = sim.rest_point_near(Eigen::Vector3d(100, 0, 0));
  const Eigen::Vector3d v = sim.launch_velocity(p, 90.0, 45.0, 1.0);
  EXPECT_NEAR(v.dot(p.normal), std::cos(std::numbers::pi / 4), 1e-12);
  EXPECT_NEAR(v.dot(sim.launch_frame(p).e2), std::sin(std::numbers::pi / 4), 1e-12);
}

TEST(Hop, BitIdenticalWithOneAndTwoThreads) {
  HOPNAV_ITOKAWA_OR_SKIP(q);
  const auto starts = surface_points(q->body, 64, 3);
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    // Everything built under the limit too (the BVH, smoothed normals and clearance grid are parallel).
    const HopSimulator sim(q->body, *q->cached, q->spin);
    std::vector<HopResult> out(starts.size());
    tbb::parallel_for(std::size_t{0}, starts.size(), [&](std::size_t i) {
      out[i] = sim.hop(sim.rest_point_near(starts[i]), 45.0 * static_cast<double>(i % 8), 0.02 + 0.002 * static_cast<double>(i % 10), 99, i);
    });
    return out;
  };
  const auto one = run(1), two = run(2);
  for (std::size_t i = 0; i < starts.size(); ++i) {
    ASSERT_EQ(one[i].outcome, two[i].outcome) << i;
    ASSERT_EQ(one[i].time_s, two[i].time_s) << i;
    ASSERT_EQ(one[i].rest.position, two[i].rest.position) << i;
    ASSERT_EQ(one[i].contacts, two[i].contacts) << i;
  }
  // A different index is a different draw.
  const HopSimulator sim(q->body, *q->cached, q->spin);
  const HopResult a = sim.hop(sim.rest_point_near(starts[0]), 0.0, 0.03, 99, 0);
  const HopResult b = sim.hop(sim.rest_point_near(starts[0]), 0.0, 0.03, 99, 1);
  EXPECT_NE(a.psi_deg, b.psi_deg);
}

TEST(Hop, FreeFlightConservesTheJacobiIntegral) {
  HOPNAV_ITOKAWA_OR_SKIP(q);
  HopOptions o;
  o.track_jacobi = true;
  o.relative_tolerance = 1e-11;
  o.position_tolerance_m = 1e-8;
  o.velocity_tolerance_m_s = 1e-11;
  const HopSimulator exact(q->body, *q->exact, q->spin, o);
  const auto starts = surface_points(q->body, 6, 8);
  double worst = 0.0;
  int arcs = 0;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const HopResult r = exact.hop(exact.rest_point_near(starts[i]), 60.0 * static_cast<double>(i), 0.05, 5, i);
    worst = std::max(worst, r.max_jacobi_drift);
    arcs += r.bounces;
  }
  std::printf("exact field: largest Jacobi drift over one arc %.3e (%d arcs)\n", worst, arcs);
  EXPECT_LT(worst, 1e-9);
  const HopSimulator cached(q->body, *q->cached, q->spin, o);
  double cached_worst = 0.0;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    cached_worst = std::max(cached_worst, cached.hop(cached.rest_point_near(starts[i]), 60.0 * static_cast<double>(i), 0.05, 5, i).max_jacobi_drift);
  }
  // Within ~4 m of the surface the cached field's fitted cells are not continuous with their
  // neighbours, so the cached potential jumps slightly there: reported, not held to 1e-9.
  std::printf("cached field: largest Jacobi drift over one arc %.3e\n", cached_worst);
  EXPECT_LT(cached_worst, 1e-4);
}

TEST(Hop, NoTunnellingOverManyNoisyHops) {
  HOPNAV_ITOKAWA_OR_SKIP(q);
  const HopSimulator sim(q->body, *q->cached, q->spin);
  const int count = std::getenv("HOPNAV_HOPS") ? std::atoi(std::getenv("HOPNAV_HOPS")) : 100000;
  const auto starts = surface_points(q->body, count, 21);
  // Speeds up to 80 % of the surface escape speed (about 0.17 m/s), all headings.
  const double v_max = 0.8 * std::sqrt(2.0 * q->exact->gm() / 162.0);
  std::vector<HopResult> results(starts.size());
  tbb::parallel_for(std::size_t{0}, starts.size(), [&](std::size_t i) {
    core::Rng pick(7, i);
    results[i] = sim.hop(sim.rest_point_near(starts[i]), pick.uniform(0.0, 360.0), pick.uniform(0.005, v_max), 11, i);
  });
  Points3 rests(count, 3);
  std::int64_t settled = 0, escaped = 0, timeout = 0, contacts = 0, steps = 0;
  double worst_contact = 0.0;
  for (int i = 0; i < count; ++i) {
    const HopResult& r = results[static_cast<std::size_t>(i)];
    rests.row(i) = r.rest.position.transpose();
    settled += r.outcome == HopOutcome::settled;
    escaped += r.outcome == HopOutcome::escaped;
    timeout += r.outcome == HopOutcome::timeout;
    steps += r.integration_steps;
    for (Eigen::Index k = 0; k < r.contacts.rows(); ++k) {
      worst_contact = std::max(worst_contact, sim.scene().closest_point(r.contacts.row(k).transpose())->distance);
      ++contacts;
    }
  }
  std::printf("%d hops (their speed: bench/bench_hop.cpp): %lld settled, %lld escaped, %lld timeout; %lld contacts, %.1f steps/hop; "
              "worst contact off the surface %.2e m\n",
              count, static_cast<long long>(settled), static_cast<long long>(escaped),
              static_cast<long long>(timeout), static_cast<long long>(contacts), static_cast<double>(steps) / count, worst_contact);
  EXPECT_LT(worst_contact, 1e-6);
  // Rest points: within 1 cm of the surface and outside the body by the solid-angle test.
  Eigen::VectorXd u, laplacian;
  Points3 g;
  q->exact->evaluate_batch(rests, u, g, &laplacian);
  const double two_pi_g_rho = 2.0 * std::numbers::pi * q->exact->gravitational_constant() * q->exact->density();
  int bad = 0;
  for (int i = 0; i < count; ++i) {
    const HopResult& r = results[static_cast<std::size_t>(i)];
    if (r.outcome != HopOutcome::settled) continue;
    const double d = sim.scene().closest_point(r.rest.position)->distance;
    const bool outside = laplacian(i) > -two_pi_g_rho;  // solid angle below 2π
    if (d > 0.01 || !outside) ++bad;
  }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(settled, count / 2);
  // The flown arcs themselves never enter the body: every accepted state of 3000 recorded hops
  // (the same draws) is outside, and every contact is approached from outside its facet.
  HopOptions recorded;
  recorded.record_path = true;
  const HopSimulator tracer(q->body, *q->cached, q->spin, recorded);
  const int traced = std::min(count, 3000);
  std::vector<double> deepest(static_cast<std::size_t>(traced), 0.0);
  std::vector<int> wrong_side(static_cast<std::size_t>(traced), 0);
  tbb::parallel_for(0, traced, [&](int i) {
    core::Rng pick(7, static_cast<std::uint64_t>(i));
    const double psi = pick.uniform(0.0, 360.0), v = pick.uniform(0.005, v_max);
    const HopResult r = tracer.hop(tracer.rest_point_near(starts[static_cast<std::size_t>(i)]), psi, v, 11, static_cast<std::uint64_t>(i));
    for (Eigen::Index k = 0; k < r.path.rows(); ++k) {
      const Eigen::Vector3d p = r.path.row(k).tail<3>().transpose();
      deepest[static_cast<std::size_t>(i)] = std::min(deepest[static_cast<std::size_t>(i)], tracer.scene().closest_point(p)->signed_distance);
    }
    // Every contact is approached from outside its facet.
    for (double speed : r.impact_speeds) wrong_side[static_cast<std::size_t>(i)] += speed > 0.0 ? 0 : 1;
  });
  const double deepest_all = *std::min_element(deepest.begin(), deepest.end());
  std::printf("%d traced hops: deepest accepted state %.2e m (negative = inside)\n", traced, deepest_all);
  EXPECT_GE(deepest_all, -1e-9);
  EXPECT_EQ(std::accumulate(wrong_side.begin(), wrong_side.end(), 0), 0);
}
