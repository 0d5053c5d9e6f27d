#pragma once
/// A voxel grid of guaranteed clearances: for any point, a cheap lower bound on its distance to the
/// surface. It lets a trajectory skip exact segment queries while it is clearly away from the terrain.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace hopnav::raycast {

class Scene;

struct ClearanceGridOptions {
  /// Voxel edge [m]; negative: chosen so that the grid has about `target_voxels` voxels.
  double voxel_m = -1.0;
  std::int64_t target_voxels = std::int64_t{1} << 21;
  /// The grid covers the mesh's bounding box grown by this fraction of its diagonal on every side;
  /// beyond it the distance to the bounding box is the bound.
  double margin_ratio = 0.1;
};

/// Per voxel: (distance from its centre to the surface, found by a closest-point query bounded
/// at 16 voxels) − half its diagonal, rounded down. Immutable after construction; queries are
/// thread-safe and O(1).
class ClearanceGrid {
 public:
  /// Built in parallel (TBB) from the scene's surface; deterministic.
  explicit ClearanceGrid(const Scene& scene, const ClearanceGridOptions& options = {});

  /// A lower bound [m] on the distance from p (body frame, m) to the surface; 0 near it.
  [[nodiscard]] double lower_bound(const Eigen::Vector3d& p) const;
  [[nodiscard]] double voxel_m() const { return voxel_; }
  [[nodiscard]] std::int64_t voxels() const { return static_cast<std::int64_t>(bound_.size()); }

 private:
  Eigen::Vector3d box_lo_, box_hi_;  // the mesh's bounding box [m]
  Eigen::Vector3d origin_;           // grid corner [m]
  double voxel_ = 1.0;
  std::array<std::int64_t, 3> dims_{0, 0, 0};
  std::vector<float> bound_;
};

}  // namespace hopnav::raycast
