// The contact model against analytic results: bounce sequences, Coulomb's cap, sliding, the
// friction angle, restitution statistics measured from the flown arcs, and the double-precision
// contact guarantee on large bodies.
#include <gtest/gtest.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <vector>

#include "hopnav/core/random.hpp"
#include "hopnav/dynamics/hop.hpp"
#include "hopnav/mesh/surface_sampling.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hop_options.hpp"
#include "mesh_builders.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/load.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::dynamics;

namespace {

using hopnav::test::noiseless;
using hopnav::test::plate;
using hopnav::test::problem_of;

constexpr double kG = 1e-4;  // [m/s²], Itokawa-like

/// Fixed coefficients, no noise: every bounce is predictable.
HopOptions fixed(double en, double et, double mu) {
  HopOptions o = noiseless();
  o.gm_sigma_rel = 0.0;
  o.restitution_normal_min = o.restitution_normal_max = en;
  o.restitution_tangent_min = o.restitution_tangent_max = et;
  o.friction_coefficient = mu;
  return o;
}

/// The plate of half-width `half` [m] turned by `angle` [rad] about +y (downhill is +x for angle > 0).
mesh::TriMesh incline(double half, double angle) {
  mesh::TriMesh m = plate(half);
  for (Eigen::Index v = 0; v < m.vertices.rows(); ++v) {
    const double x = m.vertices(v, 0), z = m.vertices(v, 2);
    m.vertices(v, 0) = std::cos(angle) * x + std::sin(angle) * z;
    m.vertices(v, 2) = -std::sin(angle) * x + std::cos(angle) * z;
  }
  return m;
}

using hopnav::test::PointMass;

mesh::TriMesh shape_in_km(const std::filesystem::path& path) {
  mesh::LoadOptions o;
  o.units = mesh::Units::km;
  return mesh::load_mesh(path, o).mesh;
}

/// Values measured from the flown arcs against U[lo, hi]: the Kolmogorov–Smirnov distance within its
/// 99.9 % band (1.95/√n), and none outside [lo, hi] by more than `slack`.
void expect_uniform(std::vector<double> x, double lo, double hi, double slack) {
  std::sort(x.begin(), x.end());
  const auto n = static_cast<double>(x.size());
  double ks = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) ks = std::max(ks, std::abs((x[i] - lo) / (hi - lo) - (static_cast<double>(i) + 0.5) / n));
  EXPECT_LT(ks, 1.95 / std::sqrt(n));
  EXPECT_GT(x.front(), lo - slack);
  EXPECT_LT(x.back(), hi + slack);
}

}  // namespace

TEST(Contact, MultiBounceSequenceOnAPlateIsAnalytic) {
  const double en = 0.5, et = 0.8, mu = 10.0;  // μ so large Coulomb's cap never binds
  const HopOptions o = fixed(en, et, mu);
  const UniformGravity field(Eigen::Vector3d(0, 0, -kG));
  const HopSimulator sim(plate(5000.0), field, Rotation{}, o);
  const RestPoint start = sim.rest_point_near(Eigen::Vector3d::Zero());
  const double vx0 = 0.02, vz0 = 0.02;
  const HopResult r = sim.fly(start, Eigen::Vector3d(vx0, 0, vz0), 1, 0);
  // Each arc starts launch_height above the plate: z = h + vz t − g t²/2.
  const double h = o.launch_height_m;
  double t = 0.0, x = 0.0, vx = vx0, vz = vz0;
  std::vector<double> times, xs;
  for (;;) {
    const double impact = std::sqrt(vz * vz + 2.0 * kG * h);
    const double dt = (vz + impact) / kG;
    t += dt;
    x += vx * dt;
    times.push_back(t);
    xs.push_back(x);
    vz = en * impact;
    vx *= et;
    if (vz < o.slide_speed_m_s) break;
  }
  ASSERT_EQ(r.bounces, static_cast<int>(times.size()));
  for (std::size_t k = 0; k < times.size(); ++k) {
    EXPECT_NEAR(r.contact_times[k] / times[k], 1.0, 1e-6) << k;
    EXPECT_NEAR(r.contacts(static_cast<Eigen::Index>(k), 0) / xs[k], 1.0, 1e-6) << k;
  }
  // The last rebound is too slow to bounce: it slides v²/(2 μ g) and stops there.
  const double slide = vx * vx / (2.0 * mu * kG);
  EXPECT_EQ(r.outcome, HopOutcome::settled);
  EXPECT_NEAR(r.slide_m / slide, 1.0, 1e-6);
  EXPECT_NEAR(r.rest.surface(0) / (xs.back() + slide), 1.0, 1e-6);
  EXPECT_NEAR(r.time_s, times.back() + vx / (mu * kG), 1e-6 * r.time_s);
}

TEST(Contact, CoulombCapsTheTangentialImpulseAtGrazingIncidence) {
  const UniformGravity field(Eigen::Vector3d(0, 0, -kG));
  const double en = 0.5, et = 0.5, vx = 0.05, vz0 = 0.004;
  // The rebound's tangential speed, measured from the second arc (no horizontal force acts).
  auto ratio = [&](double mu) {
    const HopSimulator sim(plate(5000.0), field, Rotation{}, fixed(en, et, mu));
    const HopResult r = sim.fly(sim.rest_point_near(Eigen::Vector3d::Zero()), Eigen::Vector3d(vx, 0, vz0), 1, 0);
    EXPECT_GE(r.bounces, 2);
    return (r.contacts(1, 0) - r.contacts(0, 0)) / (r.contact_times[1] - r.contact_times[0]) / vx;
  };
  const double vn = std::sqrt(vz0 * vz0 + 2.0 * kG * 1e-3);  // impact normal speed
  // Without the cap e_t is kept; with μ = 0.2 the impulse is capped at μ(1 + e_n) v_n ≪ (1 − e_t) v_t.
  EXPECT_NEAR(ratio(10.0), et, 1e-6);
  EXPECT_NEAR(ratio(0.2), 1.0 - 0.2 * (1.0 + en) * vn / vx, 1e-6);
  EXPECT_GT(ratio(0.2), 0.9);  // a grazing impact hardly slows the rover
}

TEST(Contact, SlideLengthOnAPlateIsVSquaredOverTwoMuG) {
  const UniformGravity field(Eigen::Vector3d(0, 0, -kG));
  for (const double mu : {0.3, 0.6, 1.0}) {
    HopOptions o = fixed(0.5, 0.9, mu);
    o.min_outward_fraction = 0.0;
    const HopSimulator sim(plate(5000.0), field, Rotation{}, o);
    const double v = 0.01;
    // Released 1 mm up moving sideways: it lands at √(2 g h) (far below the slide speed) and slides.
    const HopResult r = sim.fly(sim.rest_point_near(Eigen::Vector3d::Zero()), Eigen::Vector3d(v, 0, 0), 1, 0);
    ASSERT_EQ(r.bounces, 1);
    ASSERT_EQ(r.slides, 1);
    const double vn = std::sqrt(2.0 * kG * o.launch_height_m), vs = v - mu * 1.5 * vn;
    // 1e-5: the contact time is found to the sagitta of a 1 mm piece, which shifts v_n by ~1e-8 m/s.
    EXPECT_NEAR(r.slide_m / (vs * vs / (2.0 * mu * kG)), 1.0, 1e-5) << mu;
    EXPECT_EQ(r.outcome, HopOutcome::settled);
  }
}

TEST(Contact, ABlockOnAnInclineSlidesOnlyAboveTheFrictionAngle) {
  const double mu = std::tan(30.0 * std::numbers::pi / 180.0);
  const UniformGravity field(Eigen::Vector3d(0, 0, -kG));
  for (const double angle_deg : {20.0, 29.0, 31.0, 40.0}) {
    const double angle = angle_deg * std::numbers::pi / 180.0;
    HopOptions o = fixed(0.5, 0.9, mu);
    o.max_time_s = 2000.0;
    const HopSimulator sim(incline(5000.0, angle), field, Rotation{}, o);
    const HopResult r = sim.fly(sim.rest_point_near(Eigen::Vector3d::Zero()), Eigen::Vector3d::Zero(), 1, 0);
    if (angle_deg < 30.0) {
      EXPECT_EQ(r.outcome, HopOutcome::settled) << angle_deg;
      EXPECT_LT(r.slide_m, 1e-3) << angle_deg;
    } else {
      // Still sliding at the cap. It fell 1 mm along the normal, landed with v_t = g_t t_f (less
      // the impact's tangential impulse), then slid v_t' t + ½ g (sin α − μ cos α) t².
      EXPECT_EQ(r.outcome, HopOutcome::timeout) << angle_deg;
      const double gn = kG * std::cos(angle), gt = kG * std::sin(angle);
      const double tf = std::sqrt(2.0 * o.launch_height_m / gn), vn = gn * tf, vt = gt * tf;
      const double vt_after = vt - std::min(0.1 * vt, mu * 1.5 * vn);
      const double a = gt - mu * gn, t = o.max_time_s - r.contact_times[0];
      EXPECT_NEAR(r.contact_times[0] / tf, 1.0, 1e-2) << angle_deg;  // localized in position (1 mm), not in time
      EXPECT_NEAR(r.slide_m / (vt_after * t + 0.5 * a * t * t), 1.0, 1e-3) << angle_deg;
      EXPECT_GT(r.rest.surface(0), 0.0) << "downhill";
    }
  }
}

TEST(Contact, ASlideLeavesTheSurfaceAtAConvexCrest) {
  // A flat plate (x < 0) meeting a 30° down-slope (x > 0) at a convex edge along y.
  mesh::TriMesh m;
  const double t30 = std::tan(30.0 * std::numbers::pi / 180.0);
  m.vertices.resize(6, 3);
  m.vertices << -100, -100, 0, 0, -100, 0, 0, 100, 0, -100, 100, 0, 100, -100, -100 * t30, 100, 100, -100 * t30;
  m.faces.resize(4, 3);
  m.faces << 0, 1, 2, 0, 2, 3, 1, 4, 5, 1, 5, 2;
  HopOptions o = fixed(0.5, 0.9, 0.6);
  o.slide_step_m = 0.01;
  const UniformGravity field(Eigen::Vector3d(0, 0, -kG));
  const HopSimulator sim(m, field, Rotation{}, o);
  // Released 1 mm up at x = −0.2 m moving +x at 1 cm/s: it lands at once and slides (0.83 m of
  // friction on the flat), reaching the edge at 8.7 mm/s.
  const HopResult r = sim.fly(sim.rest_point_near(Eigen::Vector3d(-0.2, 0, 0)), Eigen::Vector3d(0.01, 0, 0), 1, 0);
  EXPECT_GE(r.slides, 2);
  EXPECT_GE(r.bounces, 2);                  // it flew off the crest and landed again
  EXPECT_GT(r.contacts(1, 0), 0.0);         // on the slope
  EXPECT_LT(r.contacts(1, 2), -1e-3);       // below the crest
  EXPECT_GT(r.rest.surface(0), 0.0);
  EXPECT_EQ(r.outcome, HopOutcome::settled);
}

TEST(Contact, RestitutionMeasuredFromTheArcsFollowsItsDistribution) {
  HopOptions o = fixed(0.5, 0.9, 10.0);
  o.restitution_normal_min = 0.3;
  o.restitution_normal_max = 0.7;
  const UniformGravity field(Eigen::Vector3d(0, 0, -kG));
  const HopSimulator sim(plate(1e6), field, Rotation{}, o);
  const RestPoint start = sim.rest_point_near(Eigen::Vector3d::Zero());
  const int runs = 2000;
  std::vector<double> ratio(runs);
  tbb::parallel_for(0, runs, [&](int i) {
    const HopResult r = sim.fly(start, Eigen::Vector3d(0.01, 0, 0.05), 3, static_cast<std::uint64_t>(i));
    // Second arc: from the first contact (1 mm up) back down; its flight time gives its launch speed.
    const double dt = r.contact_times[1] - r.contact_times[0], h = o.launch_height_m;
    const double vz = (kG * dt * dt / 2.0 - h) / dt;
    ratio[static_cast<std::size_t>(i)] = vz / r.impact_speeds[0];
  });
  expect_uniform(ratio, 0.3, 0.7, 1e-6);
}

TEST(Contact, SlideLengthsFollowTheDistributionOfTheTangentialRestitution) {
  // Dropped from 16.2 mm moving at 3 mm/s along the plate, it lands at 1.8 mm/s (rebound 0.9 mm/s:
  // it slides); the Coulomb cap (1.62 mm/s) never binds, so the slide starts at e_t · 3 mm/s with e_t ~ U[0.5, 0.9]
  // and is (e_t v)² / (2 μ g) long: √(2 μ g L) / v, measured from the slide, must be U[0.5, 0.9].
  const double mu = 0.6, v = 0.003;
  HopOptions o = fixed(0.5, 0.7, mu);
  o.restitution_tangent_min = 0.5;
  o.restitution_tangent_max = 0.9;
  o.min_outward_fraction = 0.0;
  const UniformGravity field(Eigen::Vector3d(0, 0, -kG));
  const HopSimulator sim(plate(1e4), field, Rotation{}, o);
  RestPoint start = sim.rest_point_near(Eigen::Vector3d::Zero());
  start.position.z() = 0.0018 * 0.0018 / (2.0 * kG);
  const int runs = 2000;
  std::vector<double> et(runs);
  tbb::parallel_for(0, runs, [&](int i) {
    const HopResult r = sim.fly(start, Eigen::Vector3d(v, 0, 0), 4, static_cast<std::uint64_t>(i));
    EXPECT_EQ(r.bounces, 1);
    EXPECT_EQ(r.slides, 1);
    et[static_cast<std::size_t>(i)] = std::sqrt(2.0 * mu * kG * r.slide_m) / v;
  });
  expect_uniform(et, 0.5, 0.9, 1e-4);
}

TEST(Contact, GravityUncertaintyScalesEachHop) {
  HopOptions o = fixed(0.5, 0.9, 0.6);
  o.gm_sigma_rel = 0.1;
  const UniformGravity field(Eigen::Vector3d(0, 0, -kG));
  const HopSimulator sim(plate(1e6), field, Rotation{}, o);
  const RestPoint start = sim.rest_point_near(Eigen::Vector3d::Zero());
  const int runs = 4000;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < runs; ++i) {
    const HopResult r = sim.hop(start, 0.0, 0.02, 5, static_cast<std::uint64_t>(i));
    // The first arc's flight time is 2 v_z / (s g): the scale s is seen in the flight, not read back.
    const double vz = r.speed_m_s * std::cos(r.elevation_deg * std::numbers::pi / 180.0);
    const double s = 2.0 * vz / (kG * r.contact_times[0]);
    EXPECT_NEAR(s, r.gm_scale, 1e-3);
    sum += s;
    sum2 += s * s;
  }
  const double mean = sum / runs, sd = std::sqrt(sum2 / runs - mean * mean);
  EXPECT_NEAR(mean, 1.0, 4.0 * 0.1 / std::sqrt(runs));
  EXPECT_NEAR(sd, 0.1, 0.01);
}

TEST(Contact, PhysicsRecordRoundTripsAndRefusesBadValues) {
  HopOptions o;
  o.friction_coefficient = 0.45;
  o.gm_sigma_rel = 0.011;
  o.max_bounces = 17;
  const HopOptions back = parse_hop_options(describe(o), "f.h5");
  EXPECT_EQ(describe(back), describe(o));
  EXPECT_EQ(back.friction_coefficient, 0.45);
  EXPECT_EQ(back.max_bounces, 17);
  EXPECT_EQ(parse_hop_options(describe(o) + ";friction_coefficient=0.3", "f.h5").friction_coefficient, 0.3);  // the last value counts
  std::string text = describe(o);
  EXPECT_EQ(problem_of([&] { (void)parse_hop_options(text + ";spin=2", "f.h5"); }), "hop physics: unknown key spin");
  const std::string no_mu = text.substr(0, text.find("friction_coefficient")) + text.substr(text.find(';', text.find("friction_coefficient")) + 1);
  EXPECT_EQ(problem_of([&] { (void)parse_hop_options(no_mu, "f.h5"); }), "hop physics: no friction_coefficient recorded");
  const std::string bad = text.replace(text.find("friction_coefficient=0.45"), 25, "friction_coefficient=-1");
  EXPECT_EQ(problem_of([&] { (void)parse_hop_options(bad, "f.h5"); }), "hop physics: friction coefficient must be in [0, 10]");
}

/// The contact guarantee on a body: hops with the debug hook on, every accepted arc sampled
/// against the double-precision signed distance, every rest point checked. `hops` from the
/// environment (HOPNAV_CONTACT_HOPS; ctest's physics_check label runs 34,000 per body).
void check_contact_guarantee(const mesh::TriMesh& body, double period_h, double density, int default_hops) {
  const char* env = std::getenv("HOPNAV_CONTACT_HOPS");
  const int hops = env ? std::atoi(env) : default_hops;
  const double volume_gm = 6.6743e-11 * density;
  Eigen::Vector3d lo = body.vertices.colwise().minCoeff(), hi = body.vertices.colwise().maxCoeff();
  // GM of a body of this volume (the point mass stands in for its field: the guarantee is geometric).
  double volume = 0.0;
  for (Eigen::Index f = 0; f < body.num_faces(); ++f) {
    volume += body.vertices.row(body.faces(f, 0)).dot(body.vertices.row(body.faces(f, 1)).cross(body.vertices.row(body.faces(f, 2)))) / 6.0;
  }
  const PointMass field(volume_gm * volume);
  HopOptions o;
  o.check_arcs = true;
  const HopSimulator sim(body, field, Rotation::from_period(period_h * 3600.0), o);
  const double radius = 0.5 * (hi - lo).norm();
  const double v_max = 0.8 * std::sqrt(2.0 * volume_gm * volume / (0.5 * radius));
  const Points3 starts = mesh::sample_surface(body, hops, 41).points;
  std::vector<double> deepest(static_cast<std::size_t>(hops), 0.0), rest_depth(static_cast<std::size_t>(hops), 0.0);
  std::vector<int> self_hits(static_cast<std::size_t>(hops), 0);
  tbb::parallel_for(0, hops, [&](int i) {
    core::Rng pick(9, static_cast<std::uint64_t>(i));
    const RestPoint start = sim.rest_point_near(starts.row(i).transpose());
    const HopResult r = sim.hop(start, pick.uniform(0.0, 360.0), pick.uniform(0.02, 1.0) * v_max, 13, static_cast<std::uint64_t>(i));
    deepest[static_cast<std::size_t>(i)] = r.deepest_m;
    if (r.outcome != HopOutcome::escaped) rest_depth[static_cast<std::size_t>(i)] = sim.scene().closest_point(r.rest.position)->signed_distance;
    // A launch that "hits" its own start facet at once would be a float artefact.
    if (r.bounces > 0 && r.contact_times[0] < 1e-3 && r.contact_facets[0] == start.facet) self_hits[static_cast<std::size_t>(i)] = 1;
  });
  const double worst = *std::min_element(deepest.begin(), deepest.end());
  const double worst_rest = *std::min_element(rest_depth.begin(), rest_depth.end());
  int inside = 0, hits = 0;
  for (int i = 0; i < hops; ++i) {
    inside += rest_depth[static_cast<std::size_t>(i)] < 0.0;
    hits += self_hits[static_cast<std::size_t>(i)];
  }
  const auto at = std::min_element(deepest.begin(), deepest.end()) - deepest.begin();
  std::printf("%d hops (float margin %.2g m): deepest arc point %.3g m (hop %td), deepest rest %.3g m, %d rests inside, %d launch self-hits\n",
              hops, sim.scene().float_margin(), worst, at, worst_rest, inside, hits);
  EXPECT_GE(worst, -1e-3);
  EXPECT_EQ(inside, 0);
  EXPECT_EQ(hits, 0);
}

TEST(ContactGuarantee, Kleopatra) {
  HOPNAV_SHAPE_OR_SKIP(path, "kleopatra_ostro_radar_4092f.obj");
  check_contact_guarantee(shape_in_km(path), 5.385, 3600.0, 300);
}

TEST(ContactGuarantee, Eros) {
  HOPNAV_SHAPE_OR_SKIP(path, "eros_thomas_7790f.tab");
  check_contact_guarantee(shape_in_km(path), 5.270, 2670.0, 300);
}

TEST(ContactGuarantee, Itokawa49k) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell64q_49152f.ply");
  check_contact_guarantee(shape_in_km(path), 12.1324, 1900.0, 300);
}
