// Real-body checks on Itokawa: slope histogram, heat-method vs exact geodesics, spectral basis.
#include <gtest/gtest.h>

#include <chrono>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/surface_features/geodesics.hpp"
#include "hopnav/surface_features/multiscale.hpp"
#include "hopnav/surface_features/parametrization.hpp"
#include "hopnav/surface_features/spectral.hpp"
#include "hopnav/surface_features/surface_fields.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::surface_features;

// The stages' run times are measured by bench/bench_features.cpp, not here.

TEST(Itokawa, SlopeHistogramIsSensible) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell64q_49152f.ply");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const dynamics::PolyhedralGravity field(body, 1900.0);
  const SlopeFields f = compute_slope_fields(body, field, dynamics::Rotation::from_period(12.1324 * 3600.0));
  std::printf("slope of %lld vertices (exact field)\n", static_cast<long long>(body.num_vertices()));
  int bins[10] = {};
  for (Eigen::Index v = 0; v < f.slope_deg.size(); ++v) ++bins[std::min(9, static_cast<int>(f.slope_deg(v) / 10.0))];
  for (int b = 0; b < 10; ++b) {
    std::printf("  %2d-%2d deg: %5.1f %%\n", 10 * b, b == 9 ? 180 : 10 * b + 10, 100.0 * bins[b] / static_cast<double>(f.slope_deg.size()));
  }
  const double mean = f.slope_deg.mean();
  std::printf("  mean %.1f deg, max %.1f deg\n", mean, f.slope_deg.maxCoeff());
  // Itokawa is mostly gentle (mean slope in the literature: about 10-20 deg with rotation, e.g.
  // Scheeres et al. 2006), with steep flanks on the head and body; almost nothing overhangs.
  EXPECT_GT(mean, 5.0);
  EXPECT_LT(mean, 30.0);
  EXPECT_GT(bins[0] + bins[1] + bins[2], static_cast<int>(0.6 * static_cast<double>(f.slope_deg.size())));
  EXPECT_LT(bins[9], static_cast<int>(0.01 * static_cast<double>(f.slope_deg.size())));
  EXPECT_TRUE(f.geopotential.allFinite());
  EXPECT_GT(f.geopotential.minCoeff(), 0.0);
  // Multi-scale slope and roughness.
  const MultiscaleOptions options;
  const std::vector<Points3> jets = jet_normals(body, f.normal, options);
  const Roughness r = roughness(body, f.normal, options);
  for (std::size_t s = 0; s < jets.size(); ++s) {
    const Eigen::VectorXd slope = slope_against(jets[s], f.g_eff);
    const auto c = static_cast<Eigen::Index>(s);
    std::printf("  scale %4.1f m (k = %3d): slope mean %.1f deg, max %.1f; normal spread mean %.2f deg; plane residual mean %.2e\n",
                options.scales_m[s], neighbours_for_scale(body, options.scales_m[s], options.min_neighbours), slope.mean(),
                slope.maxCoeff(), r.normal_spread_deg.col(c).mean(), r.plane_residual.col(c).mean());
    EXPECT_TRUE(slope.allFinite());
    EXPECT_NEAR(slope.mean(), mean, 5.0);  // the same terrain, seen at another scale
    EXPECT_GE(r.plane_residual.col(c).minCoeff(), 0.0);
    EXPECT_LE(r.plane_residual.col(c).maxCoeff(), 1.0 / 3.0 + 1e-6);
  }
  // Larger neighbourhoods see more of the terrain's tilt.
  EXPECT_GT(r.normal_spread_deg.col(2).mean(), r.normal_spread_deg.col(0).mean());
}

TEST(Itokawa, HeatMethodMatchesExactGeodesics) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q32_12288f.obj");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  GeodesicSolver solver(body);
  double sum = 0.0, count = 0.0, worst_mean = 0.0;
  for (std::int32_t source : {17, 2000, 4321}) {
    const Eigen::VectorXd heat = solver.distances_from(source);
    const Eigen::VectorXd exact = exact_geodesic_distances(body, source);
    double s = 0.0, c = 0.0;
    for (Eigen::Index v = 0; v < exact.size(); ++v) {
      if (exact(v) < 5.0) continue;  // relative error is meaningless at the source
      s += std::abs(heat(v) - exact(v)) / exact(v);
      c += 1.0;
    }
    std::printf("source %d: mean relative error %.3f %%\n", source, 100.0 * s / c);
    worst_mean = std::max(worst_mean, s / c);
    sum += s;
    count += c;
  }
  EXPECT_LE(sum / count, 0.02);
  EXPECT_LE(worst_mean, 0.03);
}

TEST(Itokawa, EigenfunctionsAreMassOrthonormal) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell64q_49152f.ply");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const SpectralBasis b = laplacian_eigenfunctions(body);
  std::printf("64 eigenpairs of %lld vertices; lambda_1 = %.3e, lambda_63 = %.3e 1/m^2\n", static_cast<long long>(body.num_vertices()),
              b.eigenvalues(1), b.eigenvalues(63));
  const LaplaceBeltrami lb = cotangent_laplacian(body);
  const Eigen::MatrixXd gram = b.eigenfunctions.transpose() * lb.mass.asDiagonal() * b.eigenfunctions;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(64, 64)).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_NEAR(b.eigenvalues(0), 0.0, 1e-10);
  EXPECT_GT(b.eigenvalues(1), 1e-7);  // one connected surface: a single zero eigenvalue
  for (Eigen::Index k = 1; k < 64; ++k) EXPECT_GE(b.eigenvalues(k), b.eigenvalues(k - 1));
  // Each eigenfunction satisfies L phi = lambda M phi.
  for (int k : {1, 10, 63}) {
    const Eigen::VectorXd r = lb.stiffness * b.eigenfunctions.col(k) - b.eigenvalues(k) * lb.mass.cwiseProduct(b.eigenfunctions.col(k));
    EXPECT_LT(r.norm(), 1e-6 * b.eigenvalues(k) * lb.mass.cwiseProduct(b.eigenfunctions.col(k)).norm()) << k;
  }
}

TEST(Itokawa, ParametrizationHasNoFlippedTriangle) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell64q_49152f.ply");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const Parametrization p = parametrize(body);
  std::printf("%s parametrization: seam %d edges, %d flipped, overlap %.1e; angle error mean %.2f max %.1f deg; "
              "sigma1/sigma2 %.3f; mean |log2 area ratio| %.3f; fill %.2f\n",
              p.method.c_str(), p.seam_edges, p.flipped, p.overlap, p.angle_error_mean_deg, p.angle_error_max_deg,
              p.conformal_mean, p.area_log2_mean, p.fill);
  EXPECT_EQ(p.flipped, 0);
  EXPECT_EQ(p.overlap, 0.0);
  EXPECT_GE(p.corner_uv.minCoeff(), 0.0);
  EXPECT_LE(p.corner_uv.maxCoeff(), 1.0);
  EXPECT_EQ(p.corner_uv.rows(), 3 * body.num_faces());
  EXPECT_LT(p.area_log2_mean, 1.0);  // ARAP: typical triangles within 2x of their share of area
  // Off the seam every vertex has one uv whatever face it is seen from.
  int multi = 0;
  std::vector<Eigen::RowVector2d> first(static_cast<std::size_t>(body.num_vertices()), Eigen::RowVector2d(-1, -1));
  std::vector<char> split(static_cast<std::size_t>(body.num_vertices()), 0);
  for (Eigen::Index f = 0; f < body.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      auto& seen = first[static_cast<std::size_t>(body.faces(f, c))];
      if (seen(0) < 0) seen = p.corner_uv.row(3 * f + c);
      else if ((seen - p.corner_uv.row(3 * f + c)).norm() > 1e-12) split[static_cast<std::size_t>(body.faces(f, c))] = 1;
    }
  }
  for (char s : split) multi += s;
  EXPECT_LE(multi, p.seam_edges + 1);
  EXPECT_GT(multi, 0);
}
