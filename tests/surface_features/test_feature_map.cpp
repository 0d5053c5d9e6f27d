#include <gtest/gtest.h>

#include <chrono>
#include <iostream>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/surface_sampling.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/surface_features/feature_map.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::surface_features;

namespace {

struct ItokawaBody {
  SurfaceData data;
  std::unique_ptr<raycast::Scene> scene;
};

const ItokawaBody* itokawa_q32() {
  static std::unique_ptr<ItokawaBody> body = []() -> std::unique_ptr<ItokawaBody> {
    const auto path = hopnav::test::shapes_dir() / "itokawa_gaskell_q32_12288f.obj";
    if (!std::filesystem::exists(path)) return nullptr;
    auto b = std::make_unique<ItokawaBody>();
    const mesh::TriMesh m = mesh::load_mesh(path).mesh;
    const dynamics::PolyhedralGravity field(m, 1900.0);
    SurfaceDataOptions options;
    options.spectral.count = 32;
    b->data = compute_surface_data(m, field, dynamics::Rotation::from_period(12.1324 * 3600.0), options);
    b->scene = std::make_unique<raycast::Scene>(m);
    return b;
  }();
  return body.get();
}

/// Surface data of a geodesic sphere of radius 100 m (2000 kg/m³), without parametrization.
SurfaceData sphere_data(int frequency, const dynamics::Rotation& rotation) {
  mesh::TriMesh m = mesh::geodesic_sphere(frequency);
  m.vertices *= 100.0;
  const dynamics::PolyhedralGravity field(m, 2000.0);
  SurfaceDataOptions options;
  options.spectral.count = 4;
  options.parametrize = false;
  return compute_surface_data(m, field, rotation, options);
}

}  // namespace

TEST(FeatureMap, EveryFamilyIsInTheUnitIntervalWithAConstantFirst) {
  const ItokawaBody* b = itokawa_q32();
  if (!b) GTEST_SKIP() << "shape data not found";
  const std::vector<Site> sites = {{Eigen::Vector3d(-200, 0, 60), 15.0}, {Eigen::Vector3d(150, -20, 40), 10.0}};
  const FeatureMap map("xyz-monomials:3+euclid-sites+geodesic-sites+laplacian:16+slope+slope-multiscale+roughness+geopotential+"
                       "uv-monomials:2+pca:4(xyz-monomials:2+slope-multiscale)",
                       b->data, *b->scene, sites);
  // 1 + 19 + 8 + 8 + 16 + 1 + 3 + 6 + 1 + 5 + 4
  EXPECT_EQ(map.size(), 72);
  EXPECT_EQ(static_cast<Eigen::Index>(map.names().size()), map.size());
  EXPECT_EQ(map.names()[0], "constant");
  const Points3 states = mesh::sample_surface(b->data.mesh, 500000, 4).points;
  const Eigen::MatrixXd f = map.evaluate(states);  // its speed: bench/bench_features.cpp
  ASSERT_EQ(f.rows(), 500000);
  EXPECT_TRUE(f.allFinite());
  EXPECT_GE(f.minCoeff(), 0.0);
  EXPECT_LE(f.maxCoeff(), 1.0);
  EXPECT_TRUE((f.col(0).array() == 1.0).all());
  // Over the vertices each non-constant feature spans [0, 1] exactly.
  const Eigen::MatrixXd v = map.at_vertices();
  for (Eigen::Index c = 1; c < v.cols(); ++c) {
    const std::string& name = map.names()[static_cast<std::size_t>(c)];
    if (name.find("inside") != std::string::npos) continue;  // 0/1 already
    if (name.rfind("u^", 0) == 0) continue;  // uv is scaled over face corners (both sides of the seam); checked below
    EXPECT_NEAR(v.col(c).minCoeff(), 0.0, 1e-12) << map.names()[static_cast<std::size_t>(c)];
    EXPECT_NEAR(v.col(c).maxCoeff(), 1.0, 1e-12) << map.names()[static_cast<std::size_t>(c)];
  }
  // A state a few cm off the surface reads like its surface point.
  const Eigen::MatrixXd on = map.evaluate(states.topRows(100));
  Points3 lifted = states.topRows(100);
  lifted.col(2).array() += 0.03;
  EXPECT_LT((map.evaluate(lifted) - on).cwiseAbs().maxCoeff(), 0.05);
  // At a site both "inside" indicators read 1 (columns: constant, 19 monomials, 8 Euclidean, 8 geodesic).
  const Points3 at_site = sites[0].centre.transpose();
  const Eigen::MatrixXd s = map.evaluate(at_site);
  ASSERT_EQ(map.names()[1 + 19 + 2], "euclid[0].inside");
  ASSERT_EQ(map.names()[1 + 19 + 8 + 2], "geodesic[0].inside");
  EXPECT_EQ(s(0, 1 + 19 + 2), 1.0);
  EXPECT_EQ(s(0, 1 + 19 + 8 + 2), 1.0);
  // uv features come from each face's own corners, also in the faces along the seam (where a
  // vertex has a uv per side): at every face centroid u reads as one affine map of the mean of
  // that face's corner u.
  const FeatureMap uv("uv-monomials:1", b->data, *b->scene);
  ASSERT_EQ(uv.names()[1], "u^1 v^0");
  const mesh::TriMesh& m = b->data.mesh;
  Points3 centroids(m.num_faces(), 3);
  Eigen::VectorXd corner_u(m.num_faces());
  for (Eigen::Index face = 0; face < m.num_faces(); ++face) {
    centroids.row(face) = (m.vertices.row(m.faces(face, 0)) + m.vertices.row(m.faces(face, 1)) + m.vertices.row(m.faces(face, 2))) / 3.0;
    corner_u(face) = b->data.parametrization.corner_uv.block(3 * face, 0, 3, 1).mean();
  }
  const Eigen::VectorXd feature_u = uv.evaluate(centroids).col(1);
  Eigen::MatrixX2d design(m.num_faces(), 2);
  design << corner_u, Eigen::VectorXd::Ones(m.num_faces());
  const Eigen::Vector2d fit = design.colPivHouseholderQr().solve(feature_u);
  EXPECT_LT((design * fit - feature_u).cwiseAbs().maxCoeff(), 1e-6);
  Points3 nan_state(1, 3);
  nan_state << std::nan(""), 0.0, 0.0;
  EXPECT_THROW((void)map.evaluate(nan_state), InputError);
}

TEST(FeatureMap, BadSpecsAreInputErrors) {
  const ItokawaBody* b = itokawa_q32();
  if (!b) GTEST_SKIP() << "shape data not found";
  for (const char* spec : {"xyz-monomials", "xyz-monomials:0", "wavelets:3", "slope+", "pca:3(slope", "laplacian:200",
                           "euclid-sites", "slope:2"}) {
    try {
      const FeatureMap map(spec, b->data, *b->scene);
      ADD_FAILURE() << spec << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("features"), std::string::npos) << e.what();
    }
  }
  // A scene of another mesh is refused.
  mesh::TriMesh other = b->data.mesh;
  other.vertices(0, 0) += 1.0;
  const raycast::Scene other_scene(other);
  EXPECT_THROW(FeatureMap("slope", b->data, other_scene), InputError);
  SurfaceData no_uv = b->data;
  no_uv.uv.resize(0, 2);
  EXPECT_THROW(FeatureMap("uv-monomials:2", no_uv, *b->scene), InputError);
}

TEST(FeatureMap, GeodesicBearingPointsAlongTheGeodesicInTheLaunchFrame) {
  // A sphere R = 100 m spinning about +z, one site on the equator at +x. At (0, ±R, 0) the
  // geodesic toward the site runs along the equator (+x); the launch frame there has e1 = +z
  // (north) and e2 = n × e1 = ±x, so β = ±90°: cos β = 0, sin β = ±1. The features are scaled
  // over the vertices, where cos and sin both run through [−1, 1]: 0 → 0.5, ±1 → 1 or 0.
  const SurfaceData data = sphere_data(24, dynamics::Rotation::from_period(3600.0 * 10));
  const raycast::Scene scene(data.mesh);
  const FeatureMap map("geodesic-bearing", data, scene, {{Eigen::Vector3d(100, 0, 0), 5.0}}, Eigen::Vector3d::UnitZ());
  ASSERT_EQ(map.size(), 7);
  EXPECT_EQ(map.names()[1], "bearing[0].cos");
  EXPECT_EQ(map.names()[2], "bearing[0].sin");
  Points3 s(3, 3);
  s << 0, 100, 0, 0, -100, 0, 70.7, 0, 70.7;
  const Eigen::MatrixXd f = map.evaluate(s);
  EXPECT_NEAR(f(0, 1), 0.5, 0.05);
  EXPECT_NEAR(f(0, 2), 1.0, 0.05);
  EXPECT_NEAR(f(1, 1), 0.5, 0.05);
  EXPECT_NEAR(f(1, 2), 0.0, 0.05);
  // 45° north of the site the way heads due south: cos β = −1.
  EXPECT_NEAR(f(2, 1), 0.0, 0.05);
  EXPECT_NEAR(f(2, 2), 0.5, 0.05);
  // With the heading reference along +x instead, the same point's bearing rotates by 90°.
  const FeatureMap other("geodesic-bearing", data, scene, {{Eigen::Vector3d(100, 0, 0), 5.0}}, Eigen::Vector3d::UnitX());
  const Eigen::MatrixXd g = other.evaluate(s);
  EXPECT_NEAR(g(0, 1), 1.0, 0.05);  // at +y the reference is +x: straight toward the site
  EXPECT_THROW(FeatureMap("geodesic-bearing", data, scene), InputError);  // needs a site
}

TEST(FeatureMap, GeodesicBearingOfTheFirstSitesOnly) {
  const SurfaceData data = sphere_data(8, dynamics::Rotation{});
  const raycast::Scene scene(data.mesh);
  const std::vector<Site> sites = {{Eigen::Vector3d(100, 0, 0), 5.0}, {Eigen::Vector3d(0, 100, 0), 5.0}};
  EXPECT_EQ(FeatureMap("geodesic-bearing", data, scene, sites).size(), 13);
  EXPECT_EQ(FeatureMap("geodesic-bearing:1", data, scene, sites).size(), 7);
  EXPECT_THROW(FeatureMap("geodesic-bearing:3", data, scene, sites), InputError);
  EXPECT_THROW(FeatureMap("geodesic-bearing:0", data, scene, sites), InputError);
}

// The kernel averager's features: a partition of unity over the centres at every state (not
// rescaled), the first centres at the sites, each centre's own weight largest at its vertex.
TEST(FeatureMap, GeodesicKernelIsAPartitionOfUnity) {
  const ItokawaBody* b = itokawa_q32();
  if (!b) GTEST_SKIP() << "shape data not found";
  const std::vector<Site> sites = {{Eigen::Vector3d(-200, 0, 60), 15.0}};
  const FeatureMap map("geodesic-kernel:40", b->data, *b->scene, sites);
  ASSERT_EQ(map.size(), 41);
  const Points3 states = mesh::sample_surface(b->data.mesh, 20000, 9).points;
  const Eigen::MatrixXd f = map.evaluate(states);
  EXPECT_GE(f.minCoeff(), 0.0);
  EXPECT_LT((f.rightCols(40).rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-9);
  // A batch (interpolated in row blocks from a row-major copy, since 0.17) and its points one at
  // a time (read in place) give the same bits, for vertex terms and corner terms (uv).
  const FeatureMap wide("slope+geodesic-kernel:40+uv-monomials:2", b->data, *b->scene, sites);
  const Eigen::MatrixXd batch = wide.evaluate(states);
  for (const Eigen::Index i : {Eigen::Index{0}, Eigen::Index{4097}, states.rows() - 1}) {
    EXPECT_TRUE(wide.evaluate(states.row(i)) == batch.row(i)) << "point " << i;
  }
  // Near the site, the site's centre (the first) carries the most weight.
  Points3 at_site(1, 3);
  at_site.row(0) = b->scene->closest_point(sites[0].centre)->point.transpose();
  Eigen::Index best = 0;
  map.evaluate(at_site).row(0).tail(40).maxCoeff(&best);
  EXPECT_EQ(best, 0);
  // Weights spread: no state leans on one centre alone, and every centre carries some weight.
  EXPECT_LT(f.rightCols(40).rowwise().maxCoeff().minCoeff(), 1.0);
  EXPECT_TRUE((f.rightCols(40).colwise().sum().array() > 0.0).all());
  EXPECT_THROW(FeatureMap("geodesic-kernel:100000", b->data, *b->scene), InputError);
  // Each partition of unity is one scale group (rl::FqiData::scale_group); other columns stand alone.
  const FeatureMap mixed("slope+geodesic-kernel:8+geopotential+geodesic-kernel:4", b->data, *b->scene, sites);
  Eigen::VectorXi expected(15);
  expected << -1, -1, 0, 0, 0, 0, 0, 0, 0, 0, -1, 1, 1, 1, 1;
  EXPECT_EQ(mixed.scale_groups(), expected);
  Eigen::VectorXi one = Eigen::VectorXi::Zero(41);
  one(0) = -1;
  EXPECT_EQ(map.scale_groups(), one);
}

// geodesic-kernel:M:R: the same count of centres, R times denser near the sites — more centres
// carry real weight around the site, the partition of unity holds everywhere, and a refinement
// without sites is refused.
TEST(FeatureMap, RefinedGeodesicKernelResolvesTheSites) {
  const ItokawaBody* b = itokawa_q32();
  if (!b) GTEST_SKIP() << "shape data not found";
  const std::vector<Site> sites = {{Eigen::Vector3d(-200, 0, 60), 15.0}};
  const Points3 states = mesh::sample_surface(b->data.mesh, 20000, 9).points;
  const Eigen::Vector3d site = b->scene->closest_point(sites[0].centre)->point;
  // A centre lies where its weight peaks (over 20,000 states drawn by area).
  auto centres_near = [&](const char* spec) {
    const FeatureMap map(spec, b->data, *b->scene, sites);
    const Eigen::MatrixXd f = map.evaluate(states).rightCols(80);
    EXPECT_GE(f.minCoeff(), 0.0) << spec;
    EXPECT_LT((f.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-9) << spec;
    int count = 0;
    for (Eigen::Index c = 0; c < f.cols(); ++c) {
      Eigen::Index peak = 0;
      f.col(c).maxCoeff(&peak);
      count += (states.row(peak).transpose() - site).norm() < 3.0 * sites[0].radius_m ? 1 : 0;
    }
    return count;
  };
  const int uniform = centres_near("geodesic-kernel:80"), refined = centres_near("geodesic-kernel:80:4");
  std::cout << "centres within 3 site radii: uniform " << uniform << ", refined " << refined << "\n";
  EXPECT_GE(refined, 3 * uniform) << "uniform " << uniform << ", refined " << refined;
  EXPECT_THROW(FeatureMap("geodesic-kernel:80:4", b->data, *b->scene), InputError);
  EXPECT_THROW(FeatureMap("geodesic-kernel:80:0", b->data, *b->scene, sites), InputError);
}
