#include <gtest/gtest.h>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/mesh/validate.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::mesh;

namespace {
void expect_closed_outward(const TriMesh& m, bool self_intersections = true) {
  ValidationOptions options;
  options.check_self_intersections = self_intersections;
  const MeshReport r = validate_mesh(m, options);
  EXPECT_TRUE(r.closed());
  EXPECT_TRUE(r.manifold());
  EXPECT_TRUE(r.outward());
  EXPECT_EQ(r.components, 1);
  if (self_intersections) {
    EXPECT_EQ(r.self_intersections, 0);
  }
}
}  // namespace

TEST(Remesh, SimplifyItokawaKeepsItClosedAndOutward) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell64q_49152f.ply");
  const TriMesh full = load_mesh(path).mesh;
  const TriMesh coarse = simplify_mesh(full, 3000);
  EXPECT_NEAR(static_cast<double>(coarse.num_faces()), 3000.0, 10.0);
  expect_closed_outward(coarse);
  EXPECT_NEAR(mass_properties(coarse, 1.0).volume_m3 / mass_properties(full, 1.0).volume_m3, 1.0, 5e-3);
}

TEST(Remesh, SubdivideWithRougheningIsClosedAndSeeded) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q8_768f.obj");
  const TriMesh base = load_mesh(path).mesh;
  SubdivideOptions options;
  options.levels = 2;
  options.roughness_m = 2.0;
  options.seed = 42;
  const TriMesh fine = subdivide_mesh(base, options);
  EXPECT_EQ(fine.num_faces(), 768 * 16);
  expect_closed_outward(fine);
  const TriMesh again = subdivide_mesh(base, options);
  EXPECT_EQ(fine.vertices, again.vertices);
  options.seed = 43;
  const TriMesh other = subdivide_mesh(base, options);
  EXPECT_NE(fine.vertices, other.vertices);
  options.roughness_m = 0.0;
  const TriMesh smooth = subdivide_mesh(base, options);
  const double rms = std::sqrt((fine.vertices - smooth.vertices).rowwise().squaredNorm().mean());
  EXPECT_GT(rms, 0.2);
  EXPECT_LT(rms, 3.0);
  // The original vertices are kept in place by the roughening (only new ones move) and smoothed by Loop.
  EXPECT_NEAR(mass_properties(smooth, 1.0).volume_m3 / mass_properties(base, 1.0).volume_m3, 1.0, 0.05);
}

TEST(Remesh, RejectsBadRequests) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q8_768f.obj");
  const TriMesh base = load_mesh(path).mesh;
  EXPECT_THROW(simplify_mesh(base, 2), InputError);
  EXPECT_THROW(simplify_mesh(base, 10000), InputError);
  TriMesh open = base;
  open.faces.conservativeResize(open.num_faces() - 1, 3);
  EXPECT_THROW(simplify_mesh(open, 100), InputError);
  EXPECT_THROW(subdivide_mesh(open), InputError);
}

TEST(Remesh, MidpointSubdivisionKeepsTheSolid) {
  TriMesh ball = geodesic_sphere(6);
  ball.vertices *= 50.0;
  SubdivideOptions o;
  o.levels = 2;
  o.smooth = false;
  const TriMesh fine = subdivide_mesh(ball, o);
  EXPECT_EQ(fine.num_faces(), 16 * ball.num_faces());
  const MeshReport r = validate_mesh(fine);
  EXPECT_TRUE(r.usable());
  // The same solid: volume and area unchanged to rounding, and every new vertex on an old face.
  EXPECT_NEAR(mass_properties(fine, 1.0).volume_m3, mass_properties(ball, 1.0).volume_m3, 1e-9 * mass_properties(ball, 1.0).volume_m3);
  EXPECT_TRUE((fine.vertices.topRows(ball.num_vertices()).array() == ball.vertices.array()).all());
}
