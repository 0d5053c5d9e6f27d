#include <gtest/gtest.h>

#include "hopnav/mesh/load.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/raycast/clearance_grid.hpp"
#include "hopnav/raycast/scene.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::raycast;

TEST(ClearanceGrid, NeverOverstatesTheDistanceAndIsTightAwayFromTheSurface) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q16_3072f.obj");
  const Scene scene(mesh::load_mesh(path).mesh);
  ClearanceGridOptions options;
  options.target_voxels = 200000;
  const ClearanceGrid grid(scene, options);
  const mesh::Box3 box = mesh::bounding_box(scene.mesh().vertices);
  const double pad = 0.5 * box.extent().norm();
  core::Rng rng(9);
  double worst_gap = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p(rng.uniform(box.min(0) - pad, box.max(0) + pad), rng.uniform(box.min(1) - pad, box.max(1) + pad),
                            rng.uniform(box.min(2) - pad, box.max(2) + pad));
    const double d = scene.closest_point(p)->distance, bound = grid.lower_bound(p);
    ASSERT_LE(bound, d) << "at " << p.transpose();
    ASSERT_GE(bound, 0.0);
    // Within the bounded probe (16 voxels) the bound loses at most one voxel diagonal.
    if (d < 10.0 * grid.voxel_m() && ((p - box.min).array() >= 0.0).all() && ((p - box.max).array() <= 0.0).all()) {
      worst_gap = std::max(worst_gap, d - bound);
    }
  }
  EXPECT_LE(worst_gap, std::sqrt(3.0) * grid.voxel_m() * (1.0 + 1e-6));
  std::printf("%lld voxels of %.2f m; largest loss near the surface %.2f m\n", static_cast<long long>(grid.voxels()), grid.voxel_m(), worst_gap);
}
