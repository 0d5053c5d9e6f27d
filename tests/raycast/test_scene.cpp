#include <gtest/gtest.h>

#include <algorithm>

#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/raycast/scene.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::raycast;
using Eigen::Vector3d;

namespace {
mesh::TriMesh sphere(double radius, int frequency) {
  mesh::TriMesh m = mesh::geodesic_sphere(frequency);
  m.vertices *= radius;
  return m;
}
}  // namespace

TEST(Scene, SegmentHitsASphere) {
  const Scene scene(sphere(100.0, 16));
  const auto hit = scene.first_hit({-300, 0.5, 0.25}, {0, 0.5, 0.25});
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point.norm(), 100.0, 0.2);  // on the faceted sphere
  EXPECT_LT(hit->point(0), 0.0);
  EXPECT_GT(hit->normal.dot(Vector3d(-1, 0, 0)), 0.99);
  EXPECT_NEAR(hit->t, (hit->point(0) + 300.0) / 300.0, 1e-12);
  // The hit point lies on the reported face (double-precision refinement).
  const auto& m = scene.mesh();
  const Vector3d a = m.vertices.row(m.faces(hit->face, 0)).transpose();
  EXPECT_NEAR((hit->point - a).dot(hit->normal), 0.0, 1e-9);
  EXPECT_FALSE(scene.first_hit({-300, 0, 0}, {-150, 0, 0}).has_value());
  EXPECT_TRUE(scene.any_hit({-300, 0, 0}, {0, 0, 0}));
  EXPECT_FALSE(scene.any_hit({-300, 0, 0}, {-200, 0, 0}));
  const auto from_inside = scene.first_hit({0, 0, 0}, {0, 0, 300});
  ASSERT_TRUE(from_inside.has_value());
  EXPECT_GT(from_inside->normal(2), 0.99);  // leaving through the top
}

TEST(Scene, ClosestPointAndSignedDistance) {
  const Scene scene(sphere(100.0, 32));
  core::Rng rng(4);
  for (int i = 0; i < 200; ++i) {
    const Vector3d dir = Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    const double r = rng.uniform(50.0, 150.0);
    const auto c = scene.closest_point(r * dir);
    ASSERT_TRUE(c.has_value());
    EXPECT_NEAR(c->distance, std::abs(r - 100.0), 0.1);
    EXPECT_EQ(c->signed_distance < 0.0, r < 100.0 - 0.1) << r;
    EXPECT_NEAR(c->barycentric.sum(), 1.0, 1e-12);
  }
  EXPECT_FALSE(scene.closest_point({0, 0, 300}, 10.0).has_value());
}

TEST(Scene, FacesWithinMatchesBruteForce) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q16_3072f.obj");
  const mesh::TriMesh m = mesh::load_mesh(path).mesh;
  const Scene scene(m);
  core::Rng rng(9);
  for (int i = 0; i < 50; ++i) {
    const Vector3d p(rng.uniform(-300, 300), rng.uniform(-150, 150), rng.uniform(-120, 120));
    const double radius = rng.uniform(5.0, 60.0);
    std::vector<std::int32_t> found;
    scene.faces_within(p, radius, found);
    std::sort(found.begin(), found.end());
    std::vector<std::int32_t> expected;
    for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
      Vector3d w;
      int feature = 0;
      const Vector3d c = closest_point_on_triangle(p, m.vertices.row(m.faces(f, 0)).transpose(),
                                                   m.vertices.row(m.faces(f, 1)).transpose(),
                                                   m.vertices.row(m.faces(f, 2)).transpose(), w, feature);
      if ((c - p).norm() <= radius) expected.push_back(static_cast<std::int32_t>(f));
    }
    EXPECT_EQ(found, expected);
  }
}

TEST(Scene, BatchQueriesMatchSingleOnes) {
  const Scene scene(sphere(50.0, 8));
  Points3 from(3, 3), to(3, 3);
  from << -100, 0, 0, 0, -100, 1, 0, 0, 100;
  to << 0, 0, 0, 0, 0, 1, 0, 0, 60;
  Eigen::VectorXd t;
  Eigen::VectorXi face;
  Points3 point, normal;
  scene.first_hits(from, to, t, face, point, normal);
  EXPECT_GT(t(0), 0.0);
  EXPECT_GT(t(1), 0.0);
  EXPECT_EQ(face(2), -1);
  EXPECT_EQ(face(0), scene.first_hit(from.row(0).transpose(), to.row(0).transpose())->face);
  Eigen::VectorXd sd;
  scene.closest_points(to, point, sd, face);
  EXPECT_LT(sd(0), 0.0);
  EXPECT_GT(sd(2), 0.0);
}
