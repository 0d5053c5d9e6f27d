#pragma once
/// The one name for n points or vectors as matrix rows, used by every module.
#include <Eigen/Core>

namespace hopnav {

/// n×3 points or vectors, one per row (x, y, z), row-major so that each row is contiguous. Units
/// and frame are those of the function that takes or returns it.
using Points3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

}  // namespace hopnav
