#include "hopnav/mesh/repair.hpp"

#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>

#include <cmath>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "hopnav/mesh/detail/cgal_mesh.hpp"
#include "hopnav/core/error.hpp"
#include "union_find.hpp"

namespace hopnav::mesh {

namespace PMP = CGAL::Polygon_mesh_processing;
using detail::Point;
using detail::Polygon;
using detail::SurfaceMesh;

namespace {

struct CellHash {
  std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
    std::uint64_t h = 1469598103934665603ULL;
    for (auto v : c) h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ULL;
    return static_cast<std::size_t>(h);
  }
};

std::string sci(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

}  // namespace

std::int64_t weld_vertices(TriMesh& mesh, double tolerance_m) {
  const Eigen::Index n = mesh.num_vertices();
  if (n == 0 || !(tolerance_m > 0.0)) return 0;
  detail::DisjointSets sets(static_cast<std::size_t>(n));
  // Cells of size tol: two points closer than tol lie in the same or adjacent cells.
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<std::int64_t>, CellHash> grid;
  grid.reserve(static_cast<std::size_t>(n));
  auto cell_of = [&](Eigen::Index i) {
    return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(mesh.vertices(i, 0) / tolerance_m)),
                                       static_cast<std::int64_t>(std::floor(mesh.vertices(i, 1) / tolerance_m)),
                                       static_cast<std::int64_t>(std::floor(mesh.vertices(i, 2) / tolerance_m))};
  };
  const double tol2 = tolerance_m * tolerance_m;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto c = cell_of(i);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (std::int64_t j : it->second) {
            if ((mesh.vertices.row(i) - mesh.vertices.row(j)).squaredNorm() <= tol2) {
              sets.join(i, j);
            }
          }
        }
      }
    }
    grid[c].push_back(i);
  }
  std::vector<std::int32_t> remap(static_cast<std::size_t>(n), -1);
  std::int32_t count = 0;
  Points3 kept(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::int64_t root = sets.find(i);
    if (root == i) {
      kept.row(count) = mesh.vertices.row(i);
      remap[static_cast<std::size_t>(i)] = count++;
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    remap[static_cast<std::size_t>(i)] = remap[static_cast<std::size_t>(sets.find(i))];
  }
  if (count == n) return 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) mesh.faces(f, c) = remap[static_cast<std::size_t>(mesh.faces(f, c))];
  }
  mesh.vertices = kept.topRows(count);
  return n - count;
}

RepairResult repair_mesh(const TriMesh& input, const RepairOptions& options) {
  RepairResult r;
  TriMesh mesh = input;
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    if (!mesh.vertices.row(i).allFinite()) {
      throw InputError("", "vertex " + std::to_string(i) + " has a non-finite coordinate; cannot repair");
    }
  }

  const double extent = bounding_box(mesh.vertices).extent().maxCoeff();
  const double tol = options.weld_tolerance_m >= 0.0 ? options.weld_tolerance_m : 1e-6 * extent;
  r.vertices_welded = weld_vertices(mesh, tol);
  if (r.vertices_welded > 0) {
    r.changes.push_back("welded " + std::to_string(r.vertices_welded) + " vertices closer than " + sci(tol) + " m");
  }

  std::vector<Point> points;
  std::vector<Polygon> polygons;
  detail::to_soup(mesh, points, polygons);
  if (options.remove_degenerate_faces) {
    const std::size_t before = polygons.size();
    // Merges duplicate points, drops polygons with repeated vertices, duplicate polygons and
    // isolated points.
    PMP::repair_polygon_soup(points, polygons);
    r.faces_removed_degenerate += static_cast<std::int64_t>(before - polygons.size());
  }
  if (polygons.empty()) throw InputError("", "no faces left after removing degenerate ones");
  const std::size_t points_before = points.size();
  const std::vector<Point> soup_points = points;
  const std::vector<Polygon> soup_polygons = polygons;
  PMP::orient_polygon_soup(points, polygons);
  r.vertices_duplicated_non_manifold = static_cast<std::int64_t>(points.size() - points_before);
  if (r.vertices_duplicated_non_manifold > 0) {
    r.changes.push_back("split " + std::to_string(r.vertices_duplicated_non_manifold) +
                        " non-manifold vertices into separate copies");
  }
  // orient_polygon_soup keeps the polygon order; a polygon whose corners no longer follow the
  // original cyclic order (compared by position, since points may have been duplicated) was flipped.
  std::int64_t flipped = 0;
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const Point& first = soup_points[soup_polygons[f][0]];
    const Point& second = soup_points[soup_polygons[f][1]];
    for (std::size_t c = 0; c < 3; ++c) {
      if (points[polygons[f][c]] == first) {
        if (!(points[polygons[f][(c + 1) % 3]] == second)) ++flipped;
        break;
      }
    }
  }
  if (flipped > 0) {
    r.faces_reoriented += flipped;
    r.changes.push_back("reversed " + std::to_string(flipped) + " faces to make the winding consistent");
  }

  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);

  if (options.stitch_borders) {
    r.edges_stitched = static_cast<std::int64_t>(PMP::stitch_borders(sm));
    sm.collect_garbage();
    if (r.edges_stitched > 0) r.changes.push_back("stitched " + std::to_string(r.edges_stitched) + " border edge pairs");
  }
  if (options.remove_degenerate_faces) {
    const auto before = static_cast<std::int64_t>(sm.number_of_faces());
    PMP::remove_degenerate_faces(sm);
    sm.collect_garbage();
    r.faces_removed_degenerate += before - static_cast<std::int64_t>(sm.number_of_faces());
  }
  if (r.faces_removed_degenerate > 0) {
    r.changes.push_back("removed " + std::to_string(r.faces_removed_degenerate) +
                        " degenerate or duplicate faces");
  }
  if (options.keep_largest_component) {
    const auto before = static_cast<std::int64_t>(sm.number_of_faces());
    r.components_removed = static_cast<std::int64_t>(PMP::keep_largest_connected_components(sm, 1));
    sm.collect_garbage();
    r.faces_removed_components = before - static_cast<std::int64_t>(sm.number_of_faces());
    if (r.components_removed > 0) {
      r.changes.push_back("removed " + std::to_string(r.components_removed) + " smaller components (" +
                          std::to_string(r.faces_removed_components) + " faces)");
    }
  }
  if (options.max_hole_edges > 0) {
    std::vector<SurfaceMesh::Halfedge_index> cycles;
    PMP::extract_boundary_cycles(sm, std::back_inserter(cycles));
    std::int64_t added = 0;
    for (auto h : cycles) {
      std::int64_t length = 0;
      for (auto hh : CGAL::halfedges_around_face(h, sm)) {
        (void)hh;
        ++length;
      }
      if (length > options.max_hole_edges) {
        ++r.holes_left;
        continue;
      }
      std::vector<SurfaceMesh::Face_index> new_faces;
      std::vector<SurfaceMesh::Vertex_index> new_vertices;
      PMP::triangulate_and_refine_hole(sm, h, std::back_inserter(new_faces), std::back_inserter(new_vertices));
      if (new_faces.empty()) {
        ++r.holes_left;
      } else {
        ++r.holes_filled;
        added += static_cast<std::int64_t>(new_faces.size());
      }
    }
    if (r.holes_filled > 0) {
      r.changes.push_back("filled " + std::to_string(r.holes_filled) + " holes with " + std::to_string(added) + " faces");
    }
    if (r.holes_left > 0) {
      r.changes.push_back("left " + std::to_string(r.holes_left) + " holes larger than " +
                          std::to_string(options.max_hole_edges) + " edges open");
    }
  }
  sm.collect_garbage();  // CGAL's orientation functions index faces densely
  if (options.orient_outward) {
    // Winding is already consistent (orient_polygon_soup); flip each component whose signed volume
    // is negative. (CGAL's orient_to_bound_a_volume would also handle nested shells, but it
    // crashes on some Poisson outputs in CGAL 5.5, and nested shells are not valid bodies here.)
    auto component = sm.add_property_map<SurfaceMesh::Face_index, std::size_t>("f:hopnav_cc").first;
    const std::size_t count = PMP::connected_components(sm, component);
    std::vector<double> volume6(count, 0.0);
    for (auto f : sm.faces()) {
      auto h = sm.halfedge(f);
      const auto& a = sm.point(sm.source(h));
      const auto& b = sm.point(sm.target(h));
      const auto& c = sm.point(sm.target(sm.next(h)));
      volume6[component[f]] += CGAL::determinant(a - CGAL::ORIGIN, b - CGAL::ORIGIN, c - CGAL::ORIGIN);
    }
    std::vector<SurfaceMesh::Face_index> inward;
    for (auto f : sm.faces()) {
      if (volume6[component[f]] < 0.0) inward.push_back(f);
    }
    if (!inward.empty()) {
      PMP::reverse_face_orientations(inward, sm);
      r.faces_reoriented += static_cast<std::int64_t>(inward.size());
      r.changes.push_back("reversed the winding of " + std::to_string(inward.size()) + " faces to face outward");
    }
    sm.remove_property_map(component);
  }
  TriMesh out = detail::from_surface_mesh(sm);
  drop_unused_vertices(out);
  r.mesh = std::move(out);
  return r;
}

}  // namespace hopnav::mesh
