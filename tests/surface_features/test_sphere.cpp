// Analytic checks on a sphere of radius R (a 20,480-face icosphere): slope, geodesics, spectrum.
#include <gtest/gtest.h>

#include <numbers>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/surface_features/geodesics.hpp"
#include "hopnav/surface_features/multiscale.hpp"
#include "hopnav/surface_features/parametrization.hpp"
#include "hopnav/surface_features/spectral.hpp"
#include "hopnav/surface_features/surface_fields.hpp"

using namespace hopnav;
using namespace hopnav::surface_features;

namespace {

constexpr double kR = 100.0;

const mesh::TriMesh& sphere() {
  static const mesh::TriMesh m = [] {
    mesh::TriMesh s = mesh::geodesic_sphere(32);
    s.vertices *= kR;
    return s;
  }();
  return m;
}

Eigen::Index nearest_vertex(const mesh::TriMesh& m, const Eigen::Vector3d& p) {
  Eigen::Index best = 0;
  (m.vertices.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&best);
  return best;
}

}  // namespace

TEST(Sphere, SlopeIsZeroWithoutRotation) {
  ASSERT_EQ(sphere().num_faces(), 20480);
  const dynamics::PolyhedralGravity field(sphere(), 2000.0);
  const SlopeFields f = compute_slope_fields(sphere(), field, dynamics::Rotation{});
  std::printf("sphere slope: max %.3f deg, mean %.4f deg\n", f.slope_deg.maxCoeff(), f.slope_deg.mean());
  EXPECT_LE(f.slope_deg.maxCoeff(), 0.5);
  // Geopotential uniform to the faceting: U = GM/R on a sphere.
  EXPECT_NEAR(f.geopotential.mean() / (field.gm() / kR), 1.0, 5e-3);
  EXPECT_LT((f.geopotential.maxCoeff() - f.geopotential.minCoeff()) / f.geopotential.mean(), 5e-3);
  // With rotation the centrifugal term tilts effective gravity toward the equator and off the pole.
  const SlopeFields spun = compute_slope_fields(sphere(), field, dynamics::Rotation::from_period(4.0 * 3600.0));
  const Eigen::Index pole = nearest_vertex(sphere(), {0, 0, kR});
  EXPECT_LT(spun.slope_deg(pole), 0.5);
  EXPECT_GT(spun.slope_deg.maxCoeff(), 1.0);
}

TEST(Sphere, AntipodalGeodesicIsHalfTheGreatCircle) {
  GeodesicSolver solver(sphere());
  const auto north = static_cast<std::int32_t>(nearest_vertex(sphere(), {0, 0, kR}));
  const auto south = static_cast<std::int32_t>(nearest_vertex(sphere(), {0, 0, -kR}));
  const Eigen::VectorXd d = solver.distances_from(north);
  std::printf("antipodal heat-method distance %.3f m (pi R = %.3f m)\n", d(south), std::numbers::pi * kR);
  EXPECT_NEAR(d(south) / (std::numbers::pi * kR), 1.0, 0.01);
  EXPECT_EQ(d(north), 0.0);
  // The factorization is reused: a second source set gives the symmetric answer.
  const Eigen::VectorXd back = solver.distances_from(south);
  EXPECT_NEAR(back(north), d(south), 0.01 * d(south));
  // Distances from a pole follow the latitude: d = R (π/2 − asin(z/R)).
  double worst = 0.0, sum = 0.0, far_worst = 0.0;
  int count = 0;
  for (Eigen::Index v = 0; v < d.size(); ++v) {
    const double exact = kR * (std::numbers::pi / 2 - std::asin(std::clamp(sphere().vertices(v, 2) / kR, -1.0, 1.0)));
    if (exact < 10.0) continue;  // the heat method smooths the distance within a few edges of the source
    const double rel = std::abs(d(v) - exact) / exact;
    worst = std::max(worst, rel);
    if (exact > 0.25 * std::numbers::pi * kR) far_worst = std::max(far_worst, rel);
    sum += rel;
    ++count;
  }
  std::printf("distance from the pole vs R(pi/2 - latitude): mean %.3f %%, worst %.3f %%, worst beyond 45 deg %.3f %%\n",
              100.0 * sum / count, 100.0 * worst, 100.0 * far_worst);
  EXPECT_LT(sum / count, 0.01);
  EXPECT_LT(far_worst, 0.01);
}

TEST(Sphere, LaplacianSpectrumIsLTimesLPlusOneOverRSquared) {
  SpectralOptions options;
  options.count = 16;
  const SpectralBasis b = laplacian_eigenfunctions(sphere(), options);
  ASSERT_EQ(b.eigenvalues.size(), 16);
  EXPECT_NEAR(b.eigenvalues(0), 0.0, 1e-9);
  int k = 1;
  for (int l = 1; l <= 3; ++l) {
    const double expected = l * (l + 1) / (kR * kR);
    for (int m = 0; m < 2 * l + 1; ++m, ++k) {
      EXPECT_NEAR(b.eigenvalues(k) / expected, 1.0, 0.02) << "l = " << l << ", eigenvalue " << k;
    }
  }
  // Mass-orthonormal.
  const LaplaceBeltrami lb = cotangent_laplacian(sphere());
  const Eigen::MatrixXd gram = b.eigenfunctions.transpose() * lb.mass.asDiagonal() * b.eigenfunctions;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(16, 16)).cwiseAbs().maxCoeff(), 1e-8);
  // Total area and a constant first eigenfunction.
  EXPECT_NEAR(lb.mass.sum() / (4 * std::numbers::pi * kR * kR), 1.0, 2e-3);
  EXPECT_LT((b.eigenfunctions.col(0).array() - b.eigenfunctions(0, 0)).abs().maxCoeff(), 1e-6 * std::abs(b.eigenfunctions(0, 0)));
}

TEST(Sphere, JetNormalsAreRadialAndTheSurfaceIsSmooth) {
  const Points3 area = mesh::area_weighted_vertex_normals(sphere());
  const MultiscaleOptions options;  // 2, 5, 10 m
  const std::vector<Points3> jets = jet_normals(sphere(), area, options);
  ASSERT_EQ(jets.size(), 3u);
  const Roughness r = roughness(sphere(), area, options);
  for (std::size_t s = 0; s < jets.size(); ++s) {
    double worst = 0.0;
    for (Eigen::Index v = 0; v < sphere().num_vertices(); ++v) {
      const Eigen::RowVector3d radial = sphere().vertices.row(v).normalized();
      worst = std::max(worst, std::acos(std::clamp(jets[s].row(v).dot(radial), -1.0, 1.0)) * 180.0 / std::numbers::pi);
    }
    const int k = neighbours_for_scale(sphere(), options.scales_m[s], options.min_neighbours);
    std::printf("scale %.0f m (k = %d): jet normal off radial by at most %.4f deg; normal spread mean %.3f deg; plane residual max %.2e\n",
                options.scales_m[s], k, worst, r.normal_spread_deg.col(static_cast<Eigen::Index>(s)).mean(),
                r.plane_residual.col(static_cast<Eigen::Index>(s)).maxCoeff());
    EXPECT_LT(worst, 0.05);
    // On a sphere the only tilt within radius ρ is curvature: RMS angle about ρ / (R √2).
    const double rho = std::sqrt(k / (static_cast<double>(sphere().num_vertices()) / (4 * std::numbers::pi * kR * kR)) / std::numbers::pi);
    EXPECT_NEAR(r.normal_spread_deg.col(static_cast<Eigen::Index>(s)).mean(), rho / (kR * std::sqrt(2.0)) * 180.0 / std::numbers::pi,
                0.25 * rho / kR * 180.0 / std::numbers::pi);
    EXPECT_LT(r.plane_residual.col(static_cast<Eigen::Index>(s)).maxCoeff(), 1e-2);
  }
}

TEST(Sphere, EveryParametrizationMethodIsValid) {
  for (auto method : {ParametrizationMethod::arap, ParametrizationMethod::lscm, ParametrizationMethod::mean_value_square}) {
    ParametrizationOptions options;
    options.method = method;
    options.fallback = false;
    const Parametrization p = parametrize(sphere(), options);
    std::printf("%s: %d flipped, angle error mean %.2f deg, sigma1/sigma2 %.3f, |log2 A| %.3f, fill %.2f\n", p.method.c_str(), p.flipped,
                p.angle_error_mean_deg, p.conformal_mean, p.area_log2_mean, p.fill);
    EXPECT_EQ(p.flipped, 0);
    EXPECT_EQ(p.overlap, 0.0);
  }
  mesh::TriMesh open = sphere();
  open.faces.conservativeResize(open.num_faces() - 1, 3);
  EXPECT_THROW((void)parametrize(open), InputError);
}
