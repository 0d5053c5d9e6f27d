#pragma once
// Private: CGAL normal orientation used by point_cloud.cpp (kept apart so PCL and CGAL headers
// never meet in one translation unit).
#include <Eigen/Core>

#include "hopnav/mesh/point_cloud.hpp"

namespace hopnav::mesh::detail {

/// Flips `normals` (n×3, unit) so that they agree along a minimum spanning tree of the k-nearest
/// neighbour graph, seeded outward at the highest point. Normals it cannot orient become zero.
void orient_normals_outward(const Points3& points, Eigen::MatrixX3d& normals, int neighbours);

}  // namespace hopnav::mesh::detail
