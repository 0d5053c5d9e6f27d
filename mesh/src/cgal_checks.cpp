// Geometric predicates of validation: exact zero-area test and self-intersections (CGAL).
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>

#include "hopnav/mesh/detail/cgal_mesh.hpp"
#include "hopnav/mesh/validate.hpp"

namespace hopnav::mesh::detail {

namespace PMP = CGAL::Polygon_mesh_processing;

std::vector<std::int64_t> degenerate_faces(const TriMesh& mesh, std::int64_t& count,
                                           std::size_t max_examples) {
  std::vector<std::int64_t> first;
  count = 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const auto a = mesh.faces(f, 0), b = mesh.faces(f, 1), c = mesh.faces(f, 2);
    bool degenerate = a == b || b == c || a == c;
    if (!degenerate) {
      const Point pa(mesh.vertices(a, 0), mesh.vertices(a, 1), mesh.vertices(a, 2));
      const Point pb(mesh.vertices(b, 0), mesh.vertices(b, 1), mesh.vertices(b, 2));
      const Point pc(mesh.vertices(c, 0), mesh.vertices(c, 1), mesh.vertices(c, 2));
      degenerate = CGAL::collinear(pa, pb, pc);
    }
    if (degenerate) {
      ++count;
      if (first.size() < max_examples) first.push_back(f);
    }
  }
  return first;
}

std::vector<IndexPair> self_intersecting_pairs(const TriMesh& mesh, std::int64_t& count,
                                               std::size_t max_examples) {
  std::vector<Point> points;
  std::vector<Polygon> all;
  to_soup(mesh, points, all);
  // Faces with repeated indices cannot enter a halfedge mesh; they are reported as degenerate.
  std::vector<Polygon> polygons;
  std::vector<std::int64_t> original;
  for (std::size_t f = 0; f < all.size(); ++f) {
    const Polygon& p = all[f];
    if (p[0] == p[1] || p[1] == p[2] || p[0] == p[2]) continue;
    polygons.push_back(p);
    original.push_back(static_cast<std::int64_t>(f));
  }
  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons)) {
    // Duplicates non-manifold vertices so that the soup becomes a mesh; faces keep their order.
    PMP::orient_polygon_soup(points, polygons);
  }
  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  PMP::self_intersections<CGAL::Parallel_if_available_tag>(sm.faces(), sm, std::back_inserter(pairs));
  count = static_cast<std::int64_t>(pairs.size());
  std::vector<IndexPair> first;
  for (const auto& [a, b] : pairs) {
    std::int64_t fa = original[a.idx()], fb = original[b.idx()];
    first.push_back({std::min(fa, fb), std::max(fa, fb)});
  }
  std::sort(first.begin(), first.end());
  if (first.size() > max_examples) first.resize(max_examples);
  return first;
}

}  // namespace hopnav::mesh::detail
