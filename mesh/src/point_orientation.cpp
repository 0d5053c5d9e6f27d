// Consistent outward normals for a point cloud: CGAL's minimum-spanning-tree propagation (Hoppe
// et al. 1992). PCL estimates normals but only orients them toward a viewpoint, which fails on
// non-convex bodies such as contact binaries.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/property_map.h>

#include <utility>
#include <vector>

#include "point_orientation.hpp"

namespace hopnav::mesh::detail {

void orient_normals_outward(const Points3& points, Eigen::MatrixX3d& normals, int neighbours) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using Vector = Kernel::Vector_3;
  using Item = std::tuple<Point, Vector, std::size_t>;
  std::vector<Item> items;
  items.reserve(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    items.emplace_back(Point(points(i, 0), points(i, 1), points(i, 2)),
                       Vector(normals(i, 0), normals(i, 1), normals(i, 2)), static_cast<std::size_t>(i));
  }
  // The seed is the highest point, whose normal is taken to point up (+z): outward on a closed
  // body. Points it cannot reach keep their normals and are placed after the returned iterator.
  auto unoriented = CGAL::mst_orient_normals(
      items, static_cast<unsigned>(neighbours),
      CGAL::parameters::point_map(CGAL::Nth_of_tuple_property_map<0, Item>())
          .normal_map(CGAL::Nth_of_tuple_property_map<1, Item>()));
  for (auto it = items.begin(); it != items.end(); ++it) {
    const std::size_t i = std::get<2>(*it);
    const Vector& n = std::get<1>(*it);
    if (it >= unoriented) {
      normals.row(static_cast<Eigen::Index>(i)).setZero();  // dropped by the caller
    } else {
      normals.row(static_cast<Eigen::Index>(i)) << n.x(), n.y(), n.z();
    }
  }
}

}  // namespace hopnav::mesh::detail
