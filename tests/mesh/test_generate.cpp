#include <gtest/gtest.h>

#include <numbers>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/mesh/validate.hpp"

using namespace hopnav;
using namespace hopnav::mesh;

namespace {
void expect_sound(const TriMesh& m) {
  const MeshReport r = validate_mesh(m);
  EXPECT_TRUE(r.usable()) << (r.problems().empty() ? "" : r.problems().front());
  EXPECT_EQ(r.self_intersections, 0);
  EXPECT_TRUE(r.outward());
}
}  // namespace

TEST(Generate, GeodesicSphereCounts) {
  for (int n : {1, 2, 5, 16}) {
    const TriMesh s = geodesic_sphere(n);
    EXPECT_EQ(s.num_faces(), 20 * n * n);
    EXPECT_EQ(s.num_vertices(), 10 * n * n + 2);
    EXPECT_NEAR(s.vertices.rowwise().norm().maxCoeff(), 1.0, 1e-15);
    expect_sound(s);
  }
}

TEST(Generate, SphereAndEllipsoid) {
  GenerateOptions o;
  o.kind = BodyKind::sphere;
  o.radius_m = 50.0;
  o.target_faces = 5000;
  const TriMesh s = generate_body(o);
  EXPECT_EQ(s.num_faces(), 20 * 16 * 16);
  expect_sound(s);
  EXPECT_NEAR(mass_properties(s, 1.0).volume_m3 / (4.0 / 3.0 * std::numbers::pi * 125000.0), 1.0, 0.01);
  o.kind = BodyKind::ellipsoid;
  o.semi_axes_m = {30, 20, 10};
  const TriMesh e = generate_body(o);
  expect_sound(e);
  const Eigen::Vector3d extent = bounding_box(e.vertices).extent();
  EXPECT_NEAR(extent(0), 60.0, 1e-9);
  EXPECT_NEAR(extent(2), 20.0, 1e-9);
}

TEST(Generate, ContactBinaryIsItokawaLike) {
  GenerateOptions o;  // defaults: contact binary, 20480 faces
  const TriMesh body = generate_body(o);
  EXPECT_EQ(body.num_faces(), 20480);
  expect_sound(body);
  const MassProperties p = mass_properties(body, 1900.0);
  EXPECT_NEAR(p.box.extent()(0), 535.0, 1e-6);
  EXPECT_NEAR(p.box.extent()(1), 294.0, 1e-6);
  EXPECT_NEAR(p.box.extent()(2), 209.0, 1e-6);
  EXPECT_LT(p.centroid_m.norm(), 1e-6);
  // Itokawa's volume is 0.0178 km^3 for 535 x 294 x 209 m (Fujiwara et al. 2006); ours should be close.
  EXPECT_GT(p.volume_m3, 1.3e7);
  EXPECT_LT(p.volume_m3, 2.1e7);
  // A neck: the cross-section near the waist is narrower than both lobes.
  auto half_width = [&](double x0) {
    double w = 0;
    for (Eigen::Index i = 0; i < body.num_vertices(); ++i) {
      if (std::abs(body.vertices(i, 0) - x0) < 8.0) w = std::max(w, std::abs(body.vertices(i, 1)));
    }
    return w;
  };
  auto extreme = [&](double from, double to, bool largest) {
    double best = largest ? 0.0 : 1e9;
    for (double x = from; x <= to; x += 10.0) best = largest ? std::max(best, half_width(x)) : std::min(best, half_width(x));
    return best;
  };
  const double body_lobe = extreme(-200, 0, true), neck = extreme(40, 160, false), head = extreme(140, 240, true);
  EXPECT_LT(neck, 0.7 * body_lobe);
  EXPECT_LT(neck, 0.9 * head);
  EXPECT_LT(head, body_lobe);
  // Same seed, same mesh; another seed, other boulders.
  EXPECT_EQ(generate_body(o).vertices, body.vertices);
  o.seed = 2;
  EXPECT_NE(generate_body(o).vertices, body.vertices);
}

TEST(Generate, RejectsBadOptions) {
  GenerateOptions o;
  o.target_faces = 3;
  EXPECT_THROW(generate_body(o), InputError);
  o.target_faces = 1000;
  o.kind = BodyKind::sphere;
  o.radius_m = -1;
  EXPECT_THROW(generate_body(o), InputError);
  EXPECT_THROW(parse_body_kind("cube"), InputError);
}
