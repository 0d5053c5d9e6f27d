#include <gtest/gtest.h>

#include <numbers>
#include <numeric>

#include "hopnav/dynamics/gravity_mesh.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/core/random.hpp"
#include "mesh_builders.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::dynamics;

namespace {

// D'Urso (2014) cuboid, as used by tudat's polyhedron gravity tests.
constexpr double kG = 6.67259e-11;
constexpr double kRho = 2670.0;

PolyhedralGravity cuboid() { return PolyhedralGravity(hopnav::test::box_mesh(20.0, 10.0, 10.0), kRho, kG); }

void expect_rel(double actual, double expected, double tol, const char* what) {
  EXPECT_NEAR(actual, expected, tol * std::abs(expected)) << what;
}

}  // namespace

TEST(PolyhedralGravity, CuboidVertexEdgeAndFaceValues) {
  const PolyhedralGravity g = cuboid();
  const double gr = kG * kRho;
  struct Case {
    Eigen::Vector3d x;
    double u;
    Eigen::Vector3d a;
    double laplacian;
  };
  const Case cases[] = {
      {{0, 0, 0}, 3.19403761604211e-5, {2.31329148957265e-6, 1.91973919943187e-6, 1.91973919943187e-6}, -0.5 * std::numbers::pi * gr},
      {{5, 0, 0}, 3.99993558939122e-5, {9.90115534890074e-7, 3.24128042248715e-6, 3.24128042248715e-6}, -std::numbers::pi * gr},
      {{0, 3, 2}, 4.03528375471853e-5, {4.73368592565013e-6, 9.68164362892554e-7, 1.59674500375495e-6}, -2 * std::numbers::pi * gr},
  };
  for (const Case& c : cases) {
    const GravitySample s = g.evaluate(c.x);
    expect_rel(s.potential, c.u, 1e-12, "U");
    for (int k = 0; k < 3; ++k) expect_rel(s.acceleration(k), c.a(k), 1e-12, "g");
    expect_rel(s.laplacian, c.laplacian, 1e-12, "laplacian");
  }
  EXPECT_NEAR(g.evaluate({10, 5, 5}).laplacian, -4 * std::numbers::pi * gr, 1e-12 * 4 * std::numbers::pi * gr);
  EXPECT_NEAR(g.evaluate({-5, 5, 5}).laplacian, 0.0, 1e-14 * gr);
  EXPECT_TRUE(g.inside({10, 5, 5}));
  EXPECT_FALSE(g.inside({-5, 5, 5}));
}

TEST(PolyhedralGravity, FarFieldIsAPointMass) {
  // A cube has no quadrupole: at 100 radii it is a point mass to (R/r)^4.
  const PolyhedralGravity cube(hopnav::test::box_mesh(10.0, 10.0, 10.0), 2000.0);
  const double radius = std::cbrt(3.0 * 1000.0 / (4.0 * std::numbers::pi));
  for (const Eigen::Vector3d& dir : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0.6, 0.8), Eigen::Vector3d(-0.48, 0.6, -0.64)}) {
    const double r = 100.0 * radius;
    const Eigen::Vector3d x = cube.centroid() + r * dir;
    const double u = cube.potential(x);
    EXPECT_LT(std::abs(u - cube.gm() / r) / u, 1e-6);
    EXPECT_LT((cube.acceleration(x) + cube.gm() / (r * r) * dir).norm() / (cube.gm() / (r * r)), 1e-6);
  }
}

TEST(PolyhedralGravity, FarFieldOfItokawaIsPointMassPlusQuadrupole) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q16_3072f.obj");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const PolyhedralGravity g(body, 1900.0);
  const mesh::MassProperties mp = mesh::mass_properties(body, 1900.0);
  const double r = 100.0 * mp.volume_equivalent_radius_m;
  for (const Eigen::Vector3d& dir : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0.6, 0.8), Eigen::Vector3d(-0.48, 0.6, -0.64)}) {
    const Eigen::Vector3d x = g.centroid() + r * dir;
    const double u = g.potential(x);
    // MacCullagh's formula: U = GM/r + G (A + B + C - 3 I_rr) / (2 r^3).
    const double quadrupole = g.gravitational_constant() * (mp.inertia_kg_m2.trace() - 3.0 * dir.dot(mp.inertia_kg_m2 * dir)) / (2 * r * r * r);
    EXPECT_LT(std::abs(u - g.gm() / r - quadrupole) / u, 1e-6);
    EXPECT_LT(std::abs(u - g.gm() / r) / u, 1e-4);  // the quadrupole itself is ~1e-5 here
    EXPECT_LT((g.acceleration(x) + g.gm() / (r * r) * dir).norm() / (g.gm() / (r * r)), 5e-4);
  }
}

TEST(PolyhedralGravity, DerivativesMatchFiniteDifferences) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q16_3072f.obj");
  const PolyhedralGravity g(mesh::load_mesh(path).mesh, 1900.0);
  const double h = 1e-3;  // m
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(350, 20, -30), Eigen::Vector3d(0, 180, 10), Eigen::Vector3d(-100, -40, 160)}) {
    const GravitySample s = g.evaluate(x);
    Eigen::Vector3d fd_g;
    Eigen::Matrix3d fd_t;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dx = Eigen::Vector3d::Zero();
      dx(k) = h;
      fd_g(k) = (g.potential(x + dx) - g.potential(x - dx)) / (2 * h);
      fd_t.col(k) = (g.acceleration(x + dx) - g.acceleration(x - dx)) / (2 * h);
    }
    EXPECT_LT((fd_g - s.acceleration).norm() / s.acceleration.norm(), 1e-7);
    EXPECT_LT((fd_t - s.gradient).norm() / s.gradient.norm(), 1e-6);
    EXPECT_NEAR(s.gradient.trace(), 0.0, 1e-12 * s.gradient.norm());  // harmonic outside
    EXPECT_LT((s.gradient - s.gradient.transpose()).norm(), 1e-15);
  }
}

TEST(PolyhedralGravity, RejectsOpenMeshes) {
  mesh::TriMesh box = hopnav::test::box_mesh();
  box.faces.conservativeResize(11, 3);
  EXPECT_THROW(PolyhedralGravity(box, 1000.0), InputError);
  EXPECT_THROW(PolyhedralGravity(hopnav::test::box_mesh(), -1.0), InputError);
}

TEST(PolyhedralGravity, FacePotentialsSumToTheFieldAndAreConsistent) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q16_3072f.obj");
  const PolyhedralGravity g(mesh::load_mesh(path).mesh, 1900.0);
  std::vector<std::int32_t> all(g.num_faces());
  std::iota(all.begin(), all.end(), 0);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(350, 20, -30), Eigen::Vector3d(0, 150, 10), Eigen::Vector3d(10, 5, 3)}) {
    double u = 0.0;
    Eigen::Vector3d grad;
    g.face_potentials(x, all.data(), all.size(), u, grad);
    const GravitySample s = g.evaluate(x);
    EXPECT_NEAR(u, s.potential, 1e-12 * std::abs(s.potential));
    EXPECT_LT((grad - s.acceleration).norm(), 1e-10 * s.acceleration.norm());
    // A subset's gradient is the gradient of the subset's potential.
    const std::vector<std::int32_t> some(all.begin(), all.begin() + 200);
    double up, um;
    Eigen::Vector3d gs, dummy;
    g.face_potentials(x, some.data(), some.size(), u, gs);
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dx = Eigen::Vector3d::Zero();
      dx(k) = 1e-3;
      g.face_potentials(x + dx, some.data(), some.size(), up, dummy);
      g.face_potentials(x - dx, some.data(), some.size(), um, dummy);
      EXPECT_NEAR((up - um) / 2e-3, gs(k), 1e-7 * gs.norm() + 1e-15);
    }
  }
}

TEST(PolyhedralGravity, BatchesEqualSinglePointsBitForBit) {
  // evaluate_many / evaluate_batch read the arrays block by block for many points; every lane
  // adds its terms in the same order, so the values must be identical, not just close.
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q32_12288f.obj");
  const PolyhedralGravity g(mesh::load_mesh(path).mesh, 1900.0);
  core::Rng rng(11);
  std::vector<Eigen::Vector3d> xs;
  for (int i = 0; i < 45; ++i) xs.emplace_back(rng.uniform(-400, 400), rng.uniform(-300, 300), rng.uniform(-250, 250));
  xs.push_back(g.mesh().vertices.row(7).transpose());  // on a vertex
  std::vector<GravitySample> many(xs.size());
  g.evaluate_many(xs.data(), xs.size(), many.data());
  Points3 rows(static_cast<Eigen::Index>(xs.size()), 3);
  for (std::size_t q = 0; q < xs.size(); ++q) rows.row(static_cast<Eigen::Index>(q)) = xs[q].transpose();
  Eigen::VectorXd u, lap;
  Points3 acc;
  g.evaluate_batch(rows, u, acc, &lap);
  for (std::size_t q = 0; q < xs.size(); ++q) {
    const GravitySample one = g.evaluate(xs[q]);
    ASSERT_EQ(many[q].potential, one.potential) << q;
    ASSERT_EQ(many[q].acceleration, one.acceleration) << q;
    ASSERT_EQ(many[q].gradient, one.gradient) << q;
    ASSERT_EQ(many[q].laplacian, one.laplacian) << q;
    double up = 0.0;
    Eigen::Vector3d gp;
    g.potential_acceleration(xs[q], up, gp);
    const auto i = static_cast<Eigen::Index>(q);
    ASSERT_EQ(u(i), up) << q;
    ASSERT_EQ(Eigen::Vector3d(acc.row(i).transpose()), gp) << q;
    ASSERT_EQ(lap(i), one.laplacian) << q;
  }
}

TEST(PolyhedralGravity, FacePatchesSumToTheFieldOnAndOffTheSurface) {
  // Per-face potentials (vectorized where the CPU allows; dynamics_scalar_kernel runs the portable
  // loop) against the edge/face Werner–Scheeres sums: all faces give U and g near the body, on a
  // face, on an edge, at a vertex and far; a patch padded to a multiple of 8 plus the rest of the
  // faces gives the same.
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q16_3072f.obj");
  const PolyhedralGravity g(mesh::load_mesh(path).mesh, 1900.0);
  const mesh::TriMesh& m = g.mesh();
  std::vector<std::int32_t> all(g.num_faces()), some, rest;
  std::iota(all.begin(), all.end(), 0);
  for (const std::int32_t f : all) (f % 37 == 5 ? some : rest).push_back(f);  // 83 faces: not a multiple of 8
  const PolyhedralGravity::FacePatch whole = g.face_patch(all.data(), all.size()), part = g.face_patch(some.data(), some.size()),
                                     others = g.face_patch(rest.data(), rest.size());
  EXPECT_EQ(part.faces % 8, 0U);
  const Eigen::Vector3d a = m.vertices.row(m.faces(5, 0)).transpose(), b = m.vertices.row(m.faces(5, 1)).transpose(),
                        c = m.vertices.row(m.faces(5, 2)).transpose();
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(350, 20, -30), Eigen::Vector3d(10, 5, 3), Eigen::Vector3d((a + b + c) / 3.0),
                                   Eigen::Vector3d(0.5 * (a + b)), a, Eigen::Vector3d(a + 0.3 * (b - a) + Eigen::Vector3d(0.01, 0, 0))}) {
    const GravitySample s = g.evaluate(x);
    double u = 0.0, u_part = 0.0, u_rest = 0.0;
    Eigen::Vector3d grad, g_part, g_rest;
    g.face_potentials(x, whole, u, grad);
    EXPECT_NEAR(u, s.potential, 1e-11 * s.potential) << x.transpose();
    EXPECT_LT((grad - s.acceleration).norm(), 1e-9 * s.acceleration.norm()) << x.transpose();
    g.face_potentials(x, part, u_part, g_part);
    g.face_potentials(x, others, u_rest, g_rest);
    EXPECT_NEAR(u_part + u_rest, u, 1e-12 * std::abs(u)) << x.transpose();
    EXPECT_LT((g_part + g_rest - grad).norm(), 1e-10 * grad.norm()) << x.transpose();
  }
  const std::int32_t bad = static_cast<std::int32_t>(g.num_faces());
  EXPECT_THROW((void)g.face_patch(&bad, 1), Error);
}

TEST(PolyhedralGravity, SimplifiedGravityMeshErrorIsReported) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q32_12288f.obj");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const PolyhedralGravity full(body, 1900.0);
  const GravityMeshError same = compare_gravity_models(full, full, body, 1.0, 500);
  EXPECT_EQ(same.points, 500);
  EXPECT_EQ(same.max_relative, 0.0);
  const PolyhedralGravity coarse(mesh::simplify_mesh(body, 3000), 1900.0);
  const GravityMeshError e = compare_gravity_models(full, coarse, body, 1.0, 2000);
  std::printf("q32 -> 3000 faces: max %.3e, rms %.3e, max angle %.3f deg at 1 m\n", e.max_relative, e.rms_relative, e.max_angle_deg);
  EXPECT_GT(e.max_relative, 0.0);
  EXPECT_LT(e.rms_relative, 0.02);  // a few per mille: the shape changes, not the physics
  EXPECT_LT(e.max_angle_deg, 5.0);
}
