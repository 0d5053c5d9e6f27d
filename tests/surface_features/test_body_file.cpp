#include <gtest/gtest.h>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/surface_features/body_file.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::surface_features;

namespace {

/// A cached field coarse enough to build in a second on the q8 model.
dynamics::CachedFieldOptions coarse_field() {
  dynamics::CachedFieldOptions co;
  co.surface_cell_m = 16.0;
  co.altitude_m = 40.0;
  co.fit_levels = 0;
  return co;
}

/// Itokawa's physical parameters for the shape `m` read from `path`.
BodyParameters itokawa_parameters(const std::filesystem::path& path, const mesh::TriMesh& m) {
  BodyParameters p;
  p.density_kg_m3 = 1900.0;
  p.G = dynamics::kGravitationalConstant;
  p.period_s = 12.1324 * 3600.0;
  p.source_file = path.string();
  p.source_digest = mesh::mesh_digest(m);
  return p;
}

}  // namespace

TEST(BodyFile, RoundTripsAndRefusesTampering) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q8_768f.obj");
  const mesh::TriMesh m = mesh::load_mesh(path).mesh;
  const dynamics::PolyhedralGravity exact(m, 1900.0);
  const dynamics::CachedFieldOptions co = coarse_field();
  const dynamics::CachedField cached(exact, co);
  SurfaceDataOptions so;
  so.spectral.count = 12;
  StageTimings timings;
  const SurfaceData data = compute_surface_data(m, cached, dynamics::Rotation::from_period(12.1324 * 3600.0), so, &timings);
  EXPECT_EQ(timings.size(), 4u);
  const BodyParameters p = itokawa_parameters(path, m);
  hopnav::test::TempDir dir;
  const auto file = dir / "body.h5";
  save_body_file(file, p, data, &cached, timings);
  EXPECT_TRUE(is_body_file(file));
  const BodyFile b = load_body_file(file);
  EXPECT_TRUE(b.has_cached_field);
  EXPECT_EQ(b.parameters.source_digest, p.source_digest);
  EXPECT_EQ(b.data.mesh.vertices, m.vertices);
  EXPECT_EQ(b.data.mesh.faces, m.faces);
  EXPECT_EQ(b.data.slope.slope_deg, data.slope.slope_deg);
  EXPECT_EQ(b.data.slope_multiscale_deg, data.slope_multiscale_deg);
  EXPECT_EQ(b.data.roughness.plane_residual, data.roughness.plane_residual);
  EXPECT_EQ(b.data.spectral.eigenfunctions, data.spectral.eigenfunctions);
  EXPECT_EQ(b.timings.at("spectral"), timings.at("spectral"));
  EXPECT_EQ(b.data.uv, data.uv);
  EXPECT_EQ(b.data.parametrization.corner_uv, data.parametrization.corner_uv);
  EXPECT_EQ(b.data.parametrization.method, data.parametrization.method);
  const dynamics::CachedField again = load_cached_field(file, exact, m);
  const Eigen::Vector3d x(0.0, 0.0, 150.0);
  EXPECT_EQ(again.acceleration(x), cached.acceleration(x));
  // A file whose mesh was changed behind its digest is refused.
  {
    core::H5File f(file, core::H5File::Mode::readwrite);
    std::vector<double> v = f.read_doubles("/body/vertices");
    v[0] += 1.0;
    f.remove("/body/vertices");
    f.write("/body/vertices", v.data(), {v.size() / 3, 3});
  }
  EXPECT_THROW((void)load_body_file(file), InputError);
  // A dataset of the wrong width is refused before it is copied anywhere.
  save_body_file(file, p, data, &cached, timings);
  {
    core::H5File f(file, core::H5File::Mode::readwrite);
    const std::vector<double> narrow(static_cast<std::size_t>(2 * m.num_vertices()), 0.5);
    f.remove("/surface/vertex_normals");
    f.write("/surface/vertex_normals", narrow.data(), {static_cast<std::uint64_t>(m.num_vertices()), 2});
  }
  EXPECT_THROW((void)load_body_file(file), InputError);
  EXPECT_FALSE(is_body_file(dir.write("other.h5", "plain text")));
  EXPECT_THROW((void)load_body_file(dir / "missing.h5"), InputError);
}

TEST(BodyFile, CarriesASimplifiedGravityMesh) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q8_768f.obj");
  const mesh::TriMesh m = mesh::load_mesh(path).mesh;
  GravityMesh g;
  g.mesh = mesh::simplify_mesh(m, 300);
  const dynamics::PolyhedralGravity full(m, 1900.0), coarse(g.mesh, 1900.0);
  g.error = dynamics::compare_gravity_models(full, coarse, m, 1.0);
  const dynamics::CachedFieldOptions co = coarse_field();
  const dynamics::CachedField cached(coarse, co, &m);
  SurfaceDataOptions so;
  so.spectral.count = 6;
  const SurfaceData data = compute_surface_data(m, cached, dynamics::Rotation::from_period(12.1324 * 3600.0), so);
  BodyParameters p = itokawa_parameters(path, m);
  hopnav::test::TempDir dir;
  const auto file = dir / "body.h5";
  EXPECT_THROW(save_body_file(file, p, data, &cached, {}, &g), Error);  // the digest must name the gravity mesh
  p.gravity_digest = mesh::mesh_digest(g.mesh);
  EXPECT_THROW(save_body_file(file, p, data, &cached, {}, &g), Error);  // ... and its face count
  p.gravity_faces = g.mesh.num_faces();
  save_body_file(file, p, data, &cached, {}, &g);
  const BodyFile b = load_body_file(file);
  ASSERT_TRUE(b.gravity.has_value());
  EXPECT_EQ(b.gravity_mesh().faces, g.mesh.faces);
  EXPECT_EQ(b.gravity_mesh().vertices, g.mesh.vertices);
  EXPECT_EQ(b.gravity->error.max_relative, g.error.max_relative);
  EXPECT_NE(body_physics(b.parameters).find("gravity mesh " + std::to_string(g.mesh.num_faces()) + " faces"), std::string::npos);
  const dynamics::PolyhedralGravity again(b.gravity_mesh(), 1900.0);
  const Eigen::Vector3d x(0.0, 0.0, 150.0);
  EXPECT_EQ(load_cached_field(file, again, b.data.mesh).acceleration(x), cached.acceleration(x));
  EXPECT_THROW((void)load_cached_field(file, again, g.mesh), InputError);  // not the contact surface it was built for
  {
    core::H5File f(file, core::H5File::Mode::readwrite);
    std::vector<double> v = f.read_doubles("/gravity/mesh/vertices");
    v[4] += 0.5;
    f.remove("/gravity/mesh/vertices");
    f.write("/gravity/mesh/vertices", v.data(), {v.size() / 3, 3});
  }
  EXPECT_THROW((void)load_body_file(file), InputError);
}
