#include <gtest/gtest.h>

#include <fstream>

#include "hopnav/mesh/distance.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/mesh/point_cloud.hpp"
#include "hopnav/mesh/surface_sampling.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/mesh/validate.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::mesh;
using namespace hopnav::core;
using hopnav::test::TempDir;

namespace {

/// Area-weighted uniform samples on the surface with isotropic Gaussian noise (sigma per axis).
Points3 sample_surface(const TriMesh& m, Eigen::Index count, double sigma, std::uint64_t seed) {
  Points3 p = hopnav::mesh::sample_surface(m, count, seed).points;
  Rng rng(seed + 1);
  for (Eigen::Index i = 0; i < count; ++i) p.row(i) += sigma * Eigen::RowVector3d(rng.normal(), rng.normal(), rng.normal());
  return p;
}

}  // namespace

TEST(PointCloud, NoisyItokawaPointsReconstructClosely) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q32_12288f.obj");
  const TriMesh truth = load_mesh(path).mesh;
  Points3 points = sample_surface(truth, 200000, 0.5, 11);
  // A few gross outliers, as real altimetry has.
  Rng rng(5);
  for (int i = 0; i < 200; ++i) points.row(rng.below(static_cast<std::uint64_t>(points.rows()))) *= 1.3;
  const ReconstructionResult r = reconstruct_surface(points);
  EXPECT_GE(r.outliers_removed, 150);
  const MeshReport report = validate_mesh(r.mesh);
  EXPECT_TRUE(report.closed());
  EXPECT_TRUE(report.manifold());
  EXPECT_TRUE(report.outward());
  const double v_truth = mass_properties(truth, 1.0).volume_m3;
  const double v = mass_properties(r.mesh, 1.0).volume_m3;
  EXPECT_NEAR(v / v_truth, 1.0, 0.02);
  const double hausdorff = hausdorff_distance(truth, r.mesh);
  EXPECT_LT(hausdorff, 3.0);
  RecordProperty("volume_ratio", std::to_string(v / v_truth));
  RecordProperty("hausdorff_m", std::to_string(hausdorff));
  std::printf("reconstruction: volume ratio %.5f, Hausdorff %.3f m, %lld faces\n", v / v_truth, hausdorff,
              static_cast<long long>(r.mesh.num_faces()));
}

TEST(PointCloud, ReadsPcdAndPointOnlyPly) {
  TempDir dir;
  std::ofstream pcd(dir / "cloud.pcd");
  pcd << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n0.1 0.2 0.3\n0.2 0.1 0.0\n0.3 0.3 0.1\n";
  pcd.close();
  EXPECT_TRUE(is_point_cloud_file(dir / "cloud.pcd"));
  const LoadedPointCloud c = load_point_cloud(dir / "cloud.pcd");
  ASSERT_EQ(c.points.rows(), 3);
  EXPECT_EQ(c.units.name(), "km");
  EXPECT_NEAR(c.points(0, 2), 300.0, 1e-3);
  const auto ply = dir.write("points.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                           "property float z\nend_header\n250 0 0\n0 300 1\n");
  EXPECT_TRUE(is_point_cloud_file(ply));
  const LoadedPointCloud p = load_point_cloud(ply);
  EXPECT_EQ(p.points.rows(), 2);
  EXPECT_EQ(p.units.name(), "m");
  HOPNAV_SHAPE_OR_SKIP(mesh_ply, "itokawa_gaskell64q_49152f.ply");
  EXPECT_FALSE(is_point_cloud_file(mesh_ply));
}

TEST(PointCloud, BadCloudsAreInputErrors) {
  TempDir dir;
  EXPECT_THROW(load_point_cloud(dir / "missing.pcd"), InputError);
  const auto bad = dir.write("bad.pcd", "this is not a pcd\n");
  EXPECT_THROW(load_point_cloud(bad), InputError);
  Points3 few(10, 3);
  few.setRandom();
  EXPECT_THROW(reconstruct_surface(few), InputError);
}
