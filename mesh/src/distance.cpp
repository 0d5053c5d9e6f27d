#include "hopnav/mesh/distance.hpp"

#include <CGAL/Polygon_mesh_processing/distance.h>

#include "hopnav/mesh/detail/cgal_mesh.hpp"
#include "hopnav/core/error.hpp"

namespace hopnav::mesh {

namespace PMP = CGAL::Polygon_mesh_processing;

double hausdorff_distance(const TriMesh& a, const TriMesh& b, const HausdorffOptions& options) {
  if (a.num_faces() == 0 || b.num_faces() == 0) throw InputError("", "Hausdorff distance of an empty mesh");
  const detail::SurfaceMesh sa = detail::to_surface_mesh(a);
  const detail::SurfaceMesh sb = detail::to_surface_mesh(b);
  const auto np = CGAL::parameters::number_of_points_per_area_unit(options.samples_per_m2);
  return PMP::approximate_symmetric_Hausdorff_distance<CGAL::Parallel_if_available_tag>(sa, sb, np, np);
}

}  // namespace hopnav::mesh
