#include "hopnav/raycast/clearance_grid.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "hopnav/core/error.hpp"
#include "hopnav/raycast/scene.hpp"

namespace hopnav::raycast {

ClearanceGrid::ClearanceGrid(const Scene& scene, const ClearanceGridOptions& options) {
  const mesh::Box3 box = mesh::bounding_box(scene.mesh().vertices);
  box_lo_ = box.min;
  box_hi_ = box.max;
  if (!(options.margin_ratio >= 0.0) || options.target_voxels < 1) throw InputError("clearance grid", "margin and voxel count must be positive");
  const Eigen::Vector3d lo = box.min - Eigen::Vector3d::Constant(options.margin_ratio * box.extent().norm());
  const Eigen::Vector3d extent = box.extent() + Eigen::Vector3d::Constant(2.0 * options.margin_ratio * box.extent().norm());
  voxel_ = options.voxel_m > 0.0 ? options.voxel_m
                                 : std::cbrt(extent.prod() / static_cast<double>(options.target_voxels));
  if (!(voxel_ > 0.0)) throw InputError("clearance grid", "degenerate mesh bounding box");
  for (int a = 0; a < 3; ++a) dims_[static_cast<std::size_t>(a)] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(extent(a) / voxel_)));
  if (dims_[0] * dims_[1] * dims_[2] > (std::int64_t{1} << 28)) throw InputError("clearance grid", "too many voxels: raise voxel_m");
  origin_ = lo;
  bound_.assign(static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]), 0.0f);
  const double half_diagonal = 0.5 * std::sqrt(3.0) * voxel_, cap = 16.0 * voxel_;
  tbb::parallel_for(std::int64_t{0}, dims_[2], [&](std::int64_t k) {
    for (std::int64_t j = 0; j < dims_[1]; ++j) {
      for (std::int64_t i = 0; i < dims_[0]; ++i) {
        const Eigen::Vector3d c = origin_ + voxel_ * Eigen::Vector3d(static_cast<double>(i) + 0.5, static_cast<double>(j) + 0.5,
                                                                     static_cast<double>(k) + 0.5);
        const auto near = scene.closest_point(c, cap);
        const double d = std::max((near ? near->distance : cap) - half_diagonal, 0.0);
        // Round down so that single precision never overstates the clearance.
        float f = static_cast<float>(d);
        if (static_cast<double>(f) > d) f = std::nextafter(f, 0.0f);
        bound_[static_cast<std::size_t>(i + dims_[0] * (j + dims_[1] * k))] = f;
      }
    }
  });
}

double ClearanceGrid::lower_bound(const Eigen::Vector3d& p) const {
  // Outside the mesh's bounding box the distance to the box bounds the distance to the surface.
  const double to_box = (p - p.cwiseMax(box_lo_).cwiseMin(box_hi_)).norm();
  const Eigen::Vector3d q = (p - origin_) / voxel_;
  for (int a = 0; a < 3; ++a) {
    if (!(q(a) >= 0.0 && q(a) < static_cast<double>(dims_[static_cast<std::size_t>(a)]))) return to_box;
  }
  const auto i = static_cast<std::int64_t>(q(0)), j = static_cast<std::int64_t>(q(1)), k = static_cast<std::int64_t>(q(2));
  return std::max(to_box, static_cast<double>(bound_[static_cast<std::size_t>(i + dims_[0] * (j + dims_[1] * k))]));
}

}  // namespace hopnav::raycast
