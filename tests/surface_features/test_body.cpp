// surface_features::Body and preprocess_body: ownership, one scene, the spin axis from preprocess.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/surface_features/body.hpp"
#include "hopnav/surface_features/feature_map.hpp"
#include "hopnav/surface_features/preprocess.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::surface_features;

namespace {

mesh::TriMesh ellipsoid() {
  mesh::GenerateOptions o;
  o.kind = mesh::BodyKind::ellipsoid;
  o.target_faces = 500;
  o.semi_axes_m = Eigen::Vector3d(300.0, 200.0, 150.0);
  return mesh::generate_body(o);
}

PreprocessOptions options() {
  PreprocessOptions o;
  o.density_kg_m3 = 2000.0;
  o.period_s = 5.0 * 3600.0;
  o.spin_axis = Eigen::Vector3d(2.0, 0.0, 0.0);  // +x, not yet unit
  o.eigenfunctions = 4;
  o.cached_field = false;
  o.source_file = "ellipsoid.obj";
  return o;
}

}  // namespace

TEST(Preprocess, TheSpinAxisFlowsIntoTheSurfaceDataTheFileAndTheSimulator) {
  const mesh::TriMesh shape = ellipsoid();
  const PreprocessedBody pre = preprocess_body(shape, options());
  EXPECT_EQ(pre.parameters.spin_axis, Eigen::Vector3d::UnitX());
  EXPECT_EQ(pre.parameters.source_digest, mesh::mesh_digest(shape));
  // The surface fields are those of a rotation about +x, not +z.
  const dynamics::PolyhedralGravity exact(shape, 2000.0);
  const SlopeFields about_x = compute_slope_fields(shape, exact, dynamics::Rotation::from_period(5.0 * 3600.0, Eigen::Vector3d::UnitX()));
  const SlopeFields about_z = compute_slope_fields(shape, exact, dynamics::Rotation::from_period(5.0 * 3600.0));
  EXPECT_EQ(pre.data.slope.geopotential, about_x.geopotential);
  EXPECT_GT((pre.data.slope.geopotential - about_z.geopotential).cwiseAbs().maxCoeff(), 0.0);
  const test::TempDir dir;
  save_body_file(dir / "b.h5", pre);
  const auto body = Body::open(dir / "b.h5");
  EXPECT_EQ(body->parameters().spin_axis, Eigen::Vector3d::UnitX());
  EXPECT_TRUE(body->cached_field_missing());
  EXPECT_EQ(body->rotation().omega.normalized(), Eigen::Vector3d::UnitX());
  // The simulator's heading reference is the spin axis projected on the tangent plane.
  const auto sim = body->simulator();
  const dynamics::RestPoint top = sim->rest_point_near(Eigen::Vector3d(0.0, 0.0, 200.0));
  EXPECT_GT(sim->launch_frame(top).e1.dot(Eigen::Vector3d::UnitX()), 0.99);
}

TEST(Preprocess, BadOptionsNameTheOption) {
  const mesh::TriMesh shape = ellipsoid();
  PreprocessOptions o = options();
  o.spin_axis = Eigen::Vector3d::Zero();
  try {
    (void)preprocess_body(shape, o);
    FAIL() << "a zero spin axis was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "--spin-axis");
  }
  o = options();
  o.density_kg_m3 = -1.0;
  try {
    (void)preprocess_body(shape, o);
    FAIL() << "a negative density was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "--density");
  }
}

TEST(Body, OneSceneSharedBySimulatorsAndFeatureMapsThatKeepTheBodyAlive) {
  const PreprocessedBody pre = preprocess_body(ellipsoid(), options());
  std::shared_ptr<const Body> body = Body::create(pre.parameters, pre.data);
  const std::uint64_t before = raycast::Scene::builds();
  const auto a = body->simulator();
  const auto b = body->simulator();
  const std::vector<Site> sites = {{Eigen::Vector3d(300.0, 0.0, 0.0), 30.0}};
  const FeatureMap map("geodesic-sites+geodesic-bearing", body, sites);
  const FeatureMap again("geodesic-sites", body, sites);
  EXPECT_EQ(raycast::Scene::builds() - before, 1u);
  EXPECT_EQ(&a->scene(), &b->scene());
  EXPECT_EQ(&a->scene(), body->scene().get());
  // Dropping the caller's handle leaves the body alive in what was made from it.
  const std::weak_ptr<const Body> weak = body;
  body.reset();
  EXPECT_FALSE(weak.expired());
  const dynamics::RestPoint p = a->rest_point_near(Eigen::Vector3d(0.0, 0.0, 200.0));
  EXPECT_GE(p.facet, 0);
  Points3 s(1, 3);
  s.row(0) = p.surface.transpose();
  EXPECT_EQ(map.evaluate(s).cols(), map.size());
}

TEST(Body, WithCachedFieldSharesTheSceneAndTheExactModel) {
  BodyParameters p;
  p.density_kg_m3 = 2000.0;
  p.G = dynamics::kGravitationalConstant;
  p.period_s = 5.0 * 3600.0;
  const auto plain = Body::from_shape(ellipsoid(), p);
  const auto scene = plain->scene();
  const std::uint64_t before = raycast::Scene::builds();
  dynamics::CachedFieldOptions co;
  co.surface_cell_m = 75.0;  // coarse: this test is about sharing, not accuracy
  co.outer_radius_m = 700.0;
  co.fit_levels = 0;
  const auto cached = plain->with_cached_field(co);
  EXPECT_EQ(raycast::Scene::builds(), before);  // the cached field was built on the body's scene
  EXPECT_EQ(cached->scene(), scene);
  EXPECT_EQ(&cached->exact_field(), &plain->exact_field());
  ASSERT_NE(cached->cached_field(), nullptr);
  EXPECT_EQ(&cached->field(), static_cast<const dynamics::GravityField*>(cached->cached_field()));
  EXPECT_EQ(&plain->field(), static_cast<const dynamics::GravityField*>(&plain->exact_field()));
}

TEST(Preprocess, TheCachedFieldIsValidatedNearTheSurfaceStoredAndEnforced) {
  const mesh::TriMesh shape = ellipsoid();
  PreprocessOptions o = options();
  o.cached_field = true;
  o.field_validation_points = 600;
  o.field_cell_m = 20.0;  // coarse: quick to build
  std::vector<std::string> lines;
  const PreprocessedBody pre = preprocess_body(shape, o, [&](const std::string& s) { lines.push_back(s); });
  ASSERT_TRUE(pre.field_validation.has_value());
  const dynamics::NearSurfaceError& e = *pre.field_validation;
  EXPECT_EQ(e.points, 600);
  EXPECT_EQ(e.layer_m, 0.1);
  EXPECT_GT(e.max_relative, 0.0);  // a table is not the exact model
  EXPECT_LT(e.max_relative, o.max_field_error);
  std::printf("held-out error 0-10 cm up: max %.3g, p99 %.3g, rms %.3g\n", e.max_relative, e.p99_relative, e.rms_relative);
  EXPECT_LE(e.rms_relative, e.max_relative);
  EXPECT_LE(e.p99_relative, e.max_relative);
  EXPECT_LE(e.worst_height_m, 0.1);
  EXPECT_EQ(std::max({e.max_relative_faces, e.max_relative_edges, e.max_relative_vertices}), e.max_relative);
  bool printed = false;
  for (const auto& s : lines) printed |= s.find("held out, 0-10 cm above the surface (600 points") != std::string::npos;
  EXPECT_TRUE(printed);
  const test::TempDir dir;
  save_body_file(dir / "b.h5", pre);
  const BodyFile back = load_body_file(dir / "b.h5");
  ASSERT_TRUE(back.field_validation.has_value());
  EXPECT_EQ(back.field_validation->max_relative, e.max_relative);
  EXPECT_EQ(back.field_validation->points, 600);
  // A threshold below the measured error fails, naming the option.
  o.max_field_error = 0.5 * e.max_relative;
  try {
    (void)preprocess_body(shape, o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& err) {
    EXPECT_EQ(err.source(), "--max-field-error");
  }
}

TEST(FieldValidation, ComparesAtFacesEdgesAndVerticesAndSeesAWrongModel) {
  const mesh::TriMesh shape = ellipsoid();
  const dynamics::PolyhedralGravity exact(shape, 2000.0);
  const dynamics::NearSurfaceError same = dynamics::compare_near_surface(exact, exact, shape, 0.1, 300);
  EXPECT_EQ(same.max_relative, 0.0);
  const dynamics::PolyhedralGravity heavier(shape, 2200.0);  // 10 % more GM
  const dynamics::NearSurfaceError off = dynamics::compare_near_surface(heavier, exact, shape, 0.1, 300);
  EXPECT_NEAR(off.max_relative, 0.1, 1e-9);
  EXPECT_NEAR(off.max_relative_edges, 0.1, 1e-9);
  EXPECT_NEAR(off.max_relative_vertices, 0.1, 1e-9);
  EXPECT_NEAR(off.rms_relative, 0.1, 1e-9);
  // Reproducible, and a different seed is a different set of points.
  EXPECT_EQ(dynamics::compare_near_surface(heavier, exact, shape, 0.1, 300, 7).worst_height_m,
            dynamics::compare_near_surface(heavier, exact, shape, 0.1, 300, 7).worst_height_m);
}
