#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hopnav/core/error.hpp"
#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/rl/localization.hpp"
#include "hop_options.hpp"
#include "mesh_builders.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::rl;
using hopnav::test::problem_of;
using hopnav::test::TempDir;

namespace {

dynamics::RestPoint at(double x, double y) {
  dynamics::RestPoint p;
  p.surface = Eigen::Vector3d(x, y, 0.0);
  p.position = p.surface;
  return p;
}

}  // namespace

// The analytic case: a Gaussian prior N(μ₀, s₀²) (here as 40,000 equally weighted particles)
// and a Gaussian fix z with σ give the Gaussian posterior of mean (μ₀σ² + z s₀²)/(s₀² + σ²)
// and variance s₀²σ²/(s₀² + σ²) along each axis.
TEST(Localization, BeliefUpdateMatchesTheGaussianPosterior) {
  core::Rng rng(3, 0);
  const double s0 = 10.0, sigma = 5.0;
  Belief b;
  const int n = 40000;
  for (int k = 0; k < n; ++k) b.particles.push_back(at(s0 * rng.normal(), 4.0 + s0 * rng.normal()));
  b.weights = Eigen::VectorXd::Constant(n, 1.0 / n);
  const Eigen::Vector3d z(12.0, -6.0, 0.0);
  ASSERT_GT(update_belief(b, z, sigma), -std::numeric_limits<double>::infinity());
  EXPECT_NEAR(b.weights.sum(), 1.0, 1e-12);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) mean += b.weights(k) * b.particles[static_cast<std::size_t>(k)].surface;
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) var += b.weights(k) * (b.particles[static_cast<std::size_t>(k)].surface - mean).cwiseAbs2();
  const double shrink = s0 * s0 / (s0 * s0 + sigma * sigma);  // 0.8
  EXPECT_NEAR(mean(0), 0.0 + shrink * (12.0 - 0.0), 0.25);
  EXPECT_NEAR(mean(1), 4.0 + shrink * (-6.0 - 4.0), 0.25);
  const double posterior_var = s0 * s0 * sigma * sigma / (s0 * s0 + sigma * sigma);  // 20 m²
  EXPECT_NEAR(var(0), posterior_var, 0.1 * posterior_var);
  EXPECT_NEAR(var(1), posterior_var, 0.1 * posterior_var);
  // Resampling keeps the posterior and equalizes the weights.
  ASSERT_TRUE(resample_belief(b, rng));  // the fix leaves an effective size well below n/2
  EXPECT_EQ(b.weights, Eigen::VectorXd::Constant(n, 1.0 / n));
  Eigen::Vector3d after = Eigen::Vector3d::Zero();
  for (const auto& p : b.particles) after += p.surface / n;
  EXPECT_NEAR(after(0), mean(0), 0.25);
  EXPECT_NEAR(after(1), mean(1), 0.25);
}

TEST(Localization, FixFarFromEveryParticleAndRuledOutParticles) {
  Belief b;
  b.particles = {at(0, 0), at(1, 0), at(2, 0)};
  b.weights = Eigen::Vector3d(0.0, 0.5, 0.5);
  // 10 km away at σ = 1 m: the shifted logs keep it finite; the ruled-out particle stays at 0.
  ASSERT_GT(update_belief(b, Eigen::Vector3d(10000.0, 0.0, 0.0), 1.0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(b.weights(0), 0.0);
  EXPECT_NEAR(b.weights(2), 1.0, 1e-12);  // the nearer of the two by 2·10⁴ in the exponent
  // Likelihood of a fix under the belief: one particle 3σ away gives exp(−4.5).
  Belief one;
  one.particles = {at(0, 0)};
  one.weights = Eigen::VectorXd::Ones(1);
  EXPECT_NEAR(std::exp(update_belief(one, Eigen::Vector3d(6.0, 0.0, 0.0), 2.0)), std::exp(-4.5), 1e-15);
  EXPECT_NEAR(std::exp(update_belief(one, Eigen::Vector3d::Zero(), 2.0)), 1.0, 1e-15);
  b.weights = Eigen::Vector3d::Zero();
  EXPECT_EQ(update_belief(b, Eigen::Vector3d::Zero(), 1.0), -std::numeric_limits<double>::infinity());  // nothing left: the caller redraws
  EXPECT_THROW(update_belief(b, Eigen::Vector3d::Zero(), 0.0), Error);
}

TEST(Localization, FixesAreIsotropicOnTheSurfaceWithTheirSigma) {
  const mesh::TriMesh ground = hopnav::test::plate(2000.0);
  const dynamics::UniformGravity field(Eigen::Vector3d(0, 0, -1e-4));
  const dynamics::HopSimulator sim(ground, field, dynamics::Rotation{}, hopnav::test::noiseless());
  const dynamics::RestPoint rest = sim.rest_point_near(Eigen::Vector3d(10.0, -20.0, 0.0));
  core::Rng rng(5, 0);
  const int n = 4000;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d d = noisy_fix(sim, rest, 7.0, rng).surface - rest.surface;
    sum += d;
    sq += d.cwiseAbs2();
  }
  EXPECT_NEAR(sum(0) / n, 0.0, 0.5);
  EXPECT_NEAR(sum(1) / n, 0.0, 0.5);
  EXPECT_NEAR(std::sqrt(sq(0) / n), 7.0, 0.4);
  EXPECT_NEAR(std::sqrt(sq(1) / n), 7.0, 0.4);
  EXPECT_NEAR(sq(2), 0.0, 1e-9);  // on the plate
  EXPECT_EQ(noisy_fix(sim, rest, 0.0, rng).surface, rest.surface);
}

// Per-particle σ (a per-facet σ map): each particle's fix density is the 2-D Gaussian of its own σ,
// normalization included. Two particles at the same distance d from the fix, with σ = 1 and 2:
// w ∝ (1/σ²) exp(−d²/2σ²). Equal σ everywhere reproduces the uniform update bit for bit.
TEST(Localization, BeliefUpdateWithAPerParticleSigma) {
  Belief b;
  b.particles = {at(3, 0), at(-3, 0)};
  b.weights = Eigen::Vector2d(0.5, 0.5);
  const double l = update_belief(b, Eigen::Vector3d::Zero(), Eigen::Vector2d(1.0, 2.0), 1.0);
  const double w1 = std::exp(-4.5), w2 = 0.25 * std::exp(-9.0 / 8.0);
  EXPECT_NEAR(b.weights(0), w1 / (w1 + w2), 1e-14);
  EXPECT_NEAR(b.weights(1), w2 / (w1 + w2), 1e-14);
  EXPECT_NEAR(l, std::log(0.5 * w1 + 0.5 * w2), 1e-14);  // relative to the peak at σ_ref = 1
  Belief u, v;
  u.particles = v.particles = {at(0, 0), at(1, 2), at(-4, 1)};
  u.weights = v.weights = Eigen::Vector3d(0.2, 0.3, 0.5);
  const Eigen::Vector3d z(0.5, 0.5, 0.0);
  EXPECT_EQ(update_belief(u, z, 1.5), update_belief(v, z, Eigen::Vector3d::Constant(1.5), 1.5));
  EXPECT_EQ(u.weights, v.weights);
  EXPECT_THROW(update_belief(v, z, Eigen::Vector3d(1.0, 0.0, 1.0), 1.0), InputError);
  EXPECT_THROW(update_belief(v, z, Eigen::Vector2d(1.0, 1.0), 1.0), Error);
}

TEST(Localization, MapFileIsReadAndCheckedLineByLine) {
  TempDir dir;
  const auto good = dir.write("map.csv", "# sigma from image texture\nfacet,sigma_m\n0,2.5\n\n3, 10\r\n");
  const Eigen::VectorXd s = read_localization_map(good, 5, 4.0);
  EXPECT_EQ(s, (Eigen::VectorXd(5) << 2.5, 4.0, 4.0, 10.0, 4.0).finished());
  auto problem = [&](const std::string& text, double fallback = 4.0) {
    return problem_of([&] { (void)read_localization_map(dir.write("bad.csv", text), 5, fallback); });
  };
  EXPECT_EQ(problem("facet,sigma\n0,1\n"), "line 1: expected the header facet,sigma_m");
  EXPECT_EQ(problem("facet,sigma_m\n5,1\n"), "line 2: facet 5 is not one of the body's 5");
  EXPECT_EQ(problem("facet,sigma_m\n-1,1\n"), "line 2: facet -1 is not one of the body's 5");
  EXPECT_EQ(problem("facet,sigma_m\n1,0\n"), "line 2: sigma_m must be positive and finite [m]");
  EXPECT_EQ(problem("facet,sigma_m\n1,nan\n"), "line 2: sigma_m must be positive and finite [m]");
  EXPECT_EQ(problem("facet,sigma_m\n1,2\n1,3\n"), "line 3: facet 1 is listed twice");
  EXPECT_EQ(problem("facet,sigma_m\n1.5,2\n"), "line 2: facet '1.5' is not an integer");
  EXPECT_EQ(problem("facet,sigma_m\n1,2,3\n"), "line 2: expected facet,sigma_m");
  EXPECT_EQ(problem("facet,sigma_m\n1,x\n"), "line 2: sigma_m 'x' is not a number");
  EXPECT_EQ(problem(""), "empty: expected the header facet,sigma_m");
  EXPECT_EQ(problem("facet,sigma_m\n", 0.0), "must be positive with a localization map (the sigma of facets the map does not list)");
  EXPECT_THROW((void)read_localization_map(dir / "missing.csv", 5, 1.0), InputError);
}
