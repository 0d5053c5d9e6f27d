#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <numbers>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/dynamics/propagate.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/raycast/scene.hpp"
#include "itokawa_q32.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::dynamics;

namespace {

struct Errors {
  double max = 0.0, rms = 0.0;
  std::int64_t count = 0, covered = 0;
};

/// Points with surface distance in [lo, hi], uniform in volume over the region's box.
Points3 region_points(const raycast::Scene& scene, const mesh::TriMesh& body, double lo, double hi, int count,
                        std::uint64_t seed) {
  const mesh::Box3 box = mesh::bounding_box(body.vertices);
  core::Rng rng(seed);
  Points3 p(count, 3);
  int n = 0;
  while (n < count) {
    const Eigen::Vector3d x(rng.uniform(box.min(0) - hi, box.max(0) + hi), rng.uniform(box.min(1) - hi, box.max(1) + hi),
                            rng.uniform(box.min(2) - hi, box.max(2) + hi));
    const double d = scene.closest_point(x)->signed_distance;
    if (d >= lo && d <= hi) p.row(n++) = x.transpose();
  }
  return p;
}

Errors compare(const CachedField& cached, const PolyhedralGravity& exact, const Points3& points) {
  Eigen::VectorXd u;
  Points3 g;
  exact.evaluate_batch(points, u, g);
  Errors e;
  double sum = 0.0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d x = points.row(i).transpose();
    const double rel = (cached.acceleration(x) - g.row(i).transpose()).norm() / g.row(i).norm();
    e.max = std::max(e.max, rel);
    sum += rel * rel;
    e.covered += cached.covers(x) ? 1 : 0;
  }
  e.count = points.rows();
  e.rms = std::sqrt(sum / static_cast<double>(points.rows()));
  return e;
}

}  // namespace

TEST(ItokawaField, AccuracyAgainstTheExactModel) {
  HOPNAV_ITOKAWA_OR_SKIP(q);
  const mesh::TriMesh* body_ = &q->body;
  const PolyhedralGravity* exact_ = q->exact.get();
  const CachedField* cached_ = q->cached.get();
  const raycast::Scene scene(*body_);
  const double top = cached_->stats().altitude_m;
  const Errors uniform = compare(*cached_, *exact_, region_points(scene, *body_, 0.1, top, 100000, 1));
  std::printf("100k region points: max rel %.3e, rms %.3e\n", uniform.max, uniform.rms);
  EXPECT_LE(uniform.max, 1e-3);
  EXPECT_LE(uniform.rms, 1e-4);
  EXPECT_EQ(uniform.covered, uniform.count);  // the whole flight region is tabulated
  // Near the surface, where hops bounce, the same bars hold.
  const Errors near = compare(*cached_, *exact_, region_points(scene, *body_, 0.1, 5.0, 20000, 2));
  std::printf("20k points 0.1-5 m above the surface: max rel %.3e, rms %.3e\n", near.max, near.rms);
  EXPECT_LE(near.max, 1e-3);
  EXPECT_LE(near.rms, 1e-4);
  // Beyond the tables the multipole series answers.
  const Eigen::Vector3d far(1.05 * cached_->stats().outer_radius_m + 300.0, 0.0, 0.0);
  EXPECT_FALSE(cached_->covers(far));
  EXPECT_LT((cached_->acceleration(far) - exact_->acceleration(far)).norm(), 1e-5 * exact_->acceleration(far).norm());
}

TEST(ItokawaField, FreeFlightMatchesTheExactModelAndConservesEnergy) {
  HOPNAV_ITOKAWA_OR_SKIP(q);
  const PolyhedralGravity* exact_ = q->exact.get();
  const CachedField* cached_ = q->cached.get();
  // A ballistic arc like a long hop: from about 30 m above the top of the body, up and back down,
  // for 1000 s (no contact), in the rotating frame.
  const Rotation spin = Rotation::from_period(12.1324 * 3600.0);
  State y0;
  y0 << 0.0, 0.0, 150.0, 0.02, 0.01, 0.06;
  IntegratorOptions options;
  options.relative_tolerance = 1e-11;
  options.absolute_tolerance = 1e-10;
  const TrajectoryRows with_exact = propagate(*exact_, spin, y0, 1000.0, 10.0, options);
  PropagationStats stats;
  const TrajectoryRows with_cached = propagate(*cached_, spin, y0, 1000.0, 10.0, options, &stats);
  double worst = 0.0, drift = 0.0, lowest = 1e9;
  const double j0 = spin.jacobi(y0.head<3>(), y0.tail<3>(), cached_->potential(y0.head<3>()));
  for (Eigen::Index i = 0; i < with_exact.rows(); ++i) {
    const Eigen::Vector3d r(with_cached(i, 1), with_cached(i, 2), with_cached(i, 3));
    const Eigen::Vector3d v(with_cached(i, 4), with_cached(i, 5), with_cached(i, 6));
    worst = std::max(worst, (r - Eigen::Vector3d(with_exact(i, 1), with_exact(i, 2), with_exact(i, 3))).norm());
    drift = std::max(drift, std::abs(spin.jacobi(r, v, cached_->potential(r)) - j0) / std::abs(j0));
    lowest = std::min(lowest, r.norm());
    ASSERT_TRUE(cached_->covers(r)) << "left the tabulated region at row " << i;
  }
  std::printf("1000 s arc: cached vs exact position within %.3e m; Jacobi drift with the cached U %.3e; %ld steps; lowest r %.1f m\n",
              worst, drift, stats.accepted_steps, lowest);
  EXPECT_LT(worst, 0.1);
  EXPECT_LT(drift, 1e-8);
}

namespace {

/// Coarse tables on the q8 model that build in about a second (for format and logic tests).
CachedFieldOptions small_options(double altitude_m) {
  CachedFieldOptions options;
  options.surface_cell_m = 16.0;
  options.outer_radius_m = 0.0;
  options.altitude_m = altitude_m;
  options.fit_levels = 0;
  return options;
}

}  // namespace

TEST(CachedField, SavesAndLoadsIdentically) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q8_768f.obj");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const PolyhedralGravity exact(body, 1900.0);
  const CachedFieldOptions options = small_options(60.0);
  const CachedField built(exact, options);
  std::printf("small field: %lld nodes, %lld fitted\n", static_cast<long long>(built.stats().nodes),
              static_cast<long long>(built.stats().fitted_cells));
  hopnav::test::TempDir dir;
  {
    core::H5File file(dir / "body.h5", core::H5File::Mode::create);
    built.save(file);
  }
  const core::H5File file(dir / "body.h5", core::H5File::Mode::read);
  const CachedField loaded = CachedField::load(file, exact);
  EXPECT_EQ(loaded.stats().nodes, built.stats().nodes);
  EXPECT_EQ(loaded.stats().fitted_cells, built.stats().fitted_cells);
  core::Rng rng(3);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d x(rng.uniform(-350, 350), rng.uniform(-250, 250), rng.uniform(-200, 200));
    double u1, u2;
    Eigen::Vector3d g1, g2;
    built.potential_acceleration(x, u1, g1);
    loaded.potential_acceleration(x, u2, g2);
    ASSERT_EQ(u1, u2);
    ASSERT_EQ(g1, g2);
  }
  for (int i = 0; i < 200; ++i) {  // the multipole series far out
    const Eigen::Vector3d x = rng.uniform(1000.0, 5000.0) * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    ASSERT_EQ(built.acceleration(x), loaded.acceleration(x));
  }
  // Another density, or another mesh: refused, never rebuilt.
  const PolyhedralGravity denser(body, 2500.0);
  EXPECT_THROW(CachedField::load(file, denser), InputError);
  mesh::TriMesh moved = body;
  moved.vertices.col(0).array() += 1.0;
  const PolyhedralGravity shifted(moved, 1900.0);
  EXPECT_THROW(CachedField::load(file, shifted), InputError);
  EXPECT_THROW(CachedField::load(file, exact, "/nothing/here"), InputError);
}

TEST(CachedField, SimplifiedGravityMeshUnderTheFullContactSurface) {
  // preprocess --gravity-faces: values from a simplified gravity mesh, geometry from the contact
  // mesh. Outside both bodies the tables must reproduce the gravity mesh's exact field; where the
  // gravity mesh bulges out of the contact surface they continue its exterior field; against the
  // full shape they must add little to what the simplification itself costs. Loading ties them
  // to both meshes.
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q16_3072f.obj");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const mesh::TriMesh coarse = mesh::simplify_mesh(body, 800);
  const PolyhedralGravity gravity(coarse, 1900.0);
  CachedFieldOptions options;
  options.surface_cell_m = 8.0;
  options.altitude_m = 30.0;
  options.fit_levels = 1;
  const CachedField built(gravity, options, &body);
  std::printf("gravity %lld faces under contact %lld: %lld nodes, %lld fitted (%lld splits), worst fit %.2e\n",
              static_cast<long long>(coarse.num_faces()), static_cast<long long>(body.num_faces()),
              static_cast<long long>(built.stats().nodes), static_cast<long long>(built.stats().fitted_cells),
              static_cast<long long>(built.stats().split_fits), built.stats().worst_fit_residual);
  const raycast::Scene contact(body), gravity_scene(coarse);
  const Points3 near = region_points(contact, body, 0.1, 5.0, 5000, 4);
  std::vector<Eigen::Index> outside_both;
  for (Eigen::Index i = 0; i < near.rows(); ++i) {
    if (gravity_scene.closest_point(near.row(i).transpose())->signed_distance > 0.0) outside_both.push_back(i);
  }
  const auto in_gravity_body = static_cast<long long>(near.rows()) - static_cast<long long>(outside_both.size());
  Points3 clear(static_cast<Eigen::Index>(outside_both.size()), 3);
  for (std::size_t k = 0; k < outside_both.size(); ++k) clear.row(static_cast<Eigen::Index>(k)) = near.row(outside_both[k]);
  const Errors e = compare(built, gravity, clear);
  const Errors region = compare(built, gravity, region_points(contact, body, 0.1, 30.0, 5000, 5));
  // Against the full shape's exact field: the tables add little to what the simplification costs.
  const PolyhedralGravity full(body, 1900.0);
  const Errors total = compare(built, full, near);
  Eigen::VectorXd u_full, u_coarse;
  Points3 g_full, g_coarse;
  full.evaluate_batch(near, u_full, g_full);
  gravity.evaluate_batch(near, u_coarse, g_coarse);
  double simplification_max = 0.0, simplification_ss = 0.0;
  for (Eigen::Index i = 0; i < near.rows(); ++i) {
    const double rel = (g_coarse.row(i) - g_full.row(i)).norm() / g_full.row(i).norm();
    simplification_max = std::max(simplification_max, rel);
    simplification_ss += rel * rel;
  }
  const double simplification_rms = std::sqrt(simplification_ss / static_cast<double>(near.rows()));
  std::printf("5k points 0.1-5 m above the contact surface (%lld inside the gravity mesh): tables vs gravity mesh outside both "
              "max rel %.3e, rms %.3e; vs the full shape max %.3e, rms %.3e (simplification alone max %.3e, rms %.3e); 0.1-30 m: "
              "max %.3e, rms %.3e\n",
              in_gravity_body, e.max, e.rms, total.max, total.rms, simplification_max, simplification_rms,
              region.max, region.rms);
  EXPECT_GT(in_gravity_body, 50);  // the case this is about occurs
  EXPECT_EQ(e.covered, e.count);
  EXPECT_LE(e.max, 5e-3);
  EXPECT_LE(e.rms, 3e-4);
  EXPECT_LE(region.rms, 1e-3);
  EXPECT_LE(total.rms, 1.1 * simplification_rms);
  EXPECT_LE(total.max, 1.5 * simplification_max);
  hopnav::test::TempDir dir;
  {
    core::H5File file(dir / "field.h5", core::H5File::Mode::create);
    built.save(file);
  }
  const core::H5File file(dir / "field.h5", core::H5File::Mode::read);
  const CachedField loaded = CachedField::load(file, gravity, "/gravity/cached_field", &body);
  const Eigen::Vector3d x = near.row(0).transpose();
  EXPECT_EQ(loaded.acceleration(x), built.acceleration(x));
  // Another contact surface, or none (the gravity mesh itself), is refused.
  EXPECT_THROW(CachedField::load(file, gravity), InputError);
  EXPECT_THROW(CachedField::load(file, gravity, "/gravity/cached_field", &coarse), InputError);
}

TEST(CachedField, MultipoleSeriesBeyondTheTablesAndPointMassInside) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q8_768f.obj");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const PolyhedralGravity exact(body, 1900.0);
  const CachedFieldOptions options = small_options(40.0);
  const CachedField field(exact, options);
  const double reach = (body.vertices.rowwise() - exact.centroid().transpose()).rowwise().norm().maxCoeff();
  core::Rng rng(12);
  double worst = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    const Eigen::Vector3d x = exact.centroid() + reach * std::exp(rng.uniform(std::log(3.0), std::log(300.0))) * dir;
    ASSERT_FALSE(field.covers(x));
    worst = std::max(worst, (field.acceleration(x) - exact.acceleration(x)).norm() / exact.acceleration(x).norm());
  }
  std::printf("multipole series (degree %d) from 3 to 300 x the reach: max relative g error %.3e\n", options.far_degree, worst);
  EXPECT_LT(worst, 1e-5);
  // Between the tables and the series the exact model answers.
  const Eigen::Vector3d between = exact.centroid() + 2.0 * reach * Eigen::Vector3d::UnitZ();
  EXPECT_EQ(field.acceleration(between), exact.acceleration(between));
  // Deep inside: a point mass, finite and pointing at the centre.
  const Eigen::Vector3d inside = exact.centroid() + Eigen::Vector3d(30.0, 0.0, 0.0);
  ASSERT_TRUE(exact.inside(inside));
  const Eigen::Vector3d g = field.acceleration(inside);
  EXPECT_NEAR(g.normalized().dot(-Eigen::Vector3d::UnitX()), 1.0, 1e-12);
  EXPECT_NEAR(g.norm(), exact.gm() / 900.0, 1e-12 * g.norm());
}

TEST(CachedField, CorruptFilesAreInputErrors) {
  hopnav::test::TempDir dir;
  const auto junk = dir.write("junk.h5", "not an hdf5 file at all");
  EXPECT_THROW(core::H5File(junk, core::H5File::Mode::read), InputError);
  EXPECT_THROW(core::H5File(dir / "missing.h5", core::H5File::Mode::read), InputError);
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q8_768f.obj");
  const mesh::TriMesh body = mesh::load_mesh(path).mesh;
  const PolyhedralGravity exact(body, 1900.0);
  const CachedFieldOptions options = small_options(40.0);
  const CachedField built(exact, options);
  {
    core::H5File file(dir / "body.h5", core::H5File::Mode::create);
    built.save(file);
    // Tamper with a copy of the tables: a tree index far out of range.
    built.save(file, "/bad");
    std::vector<std::int32_t> tree = file.read_int32("/bad/tree");
    tree[0] = 1 << 30;
    file.remove("/bad/tree");
    file.write("/bad/tree", tree.data(), {tree.size()});
  }
  {
    const core::H5File file(dir / "body.h5", core::H5File::Mode::read);
    EXPECT_NO_THROW((void)CachedField::load(file, exact));
    EXPECT_THROW((void)CachedField::load(file, exact, "/bad"), InputError);
  }
  // A truncated copy of the file cannot be opened as HDF5.
  {
    const std::string bytes = core::read_file(dir / "body.h5");
    std::ofstream(dir / "cut.h5", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  EXPECT_THROW(
      {
        const core::H5File cut(dir / "cut.h5", core::H5File::Mode::read);
        (void)CachedField::load(cut, exact);
      },
      InputError);
}
