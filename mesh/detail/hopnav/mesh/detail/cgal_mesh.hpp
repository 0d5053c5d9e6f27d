#pragma once
// Internal (not a public header): conversions between TriMesh and CGAL's Surface_mesh, shared by
// the modules that use CGAL through the hopnav_mesh_cgal target. Include only from the few .cpp
// files that need CGAL (they dominate build time).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include <array>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::mesh::detail {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using Polygon = std::array<std::size_t, 3>;

inline void to_soup(const TriMesh& mesh, std::vector<Point>& points, std::vector<Polygon>& polygons) {
  points.clear();
  polygons.clear();
  points.reserve(static_cast<std::size_t>(mesh.num_vertices()));
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    points.emplace_back(mesh.vertices(i, 0), mesh.vertices(i, 1), mesh.vertices(i, 2));
  }
  polygons.reserve(static_cast<std::size_t>(mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    polygons.push_back({static_cast<std::size_t>(mesh.faces(f, 0)), static_cast<std::size_t>(mesh.faces(f, 1)),
                        static_cast<std::size_t>(mesh.faces(f, 2))});
  }
}

inline TriMesh from_soup(const std::vector<Point>& points, const std::vector<Polygon>& polygons) {
  TriMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    mesh.vertices.row(static_cast<Eigen::Index>(i)) << points[i].x(), points[i].y(), points[i].z();
  }
  mesh.faces.resize(static_cast<Eigen::Index>(polygons.size()), 3);
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      mesh.faces(static_cast<Eigen::Index>(f), c) = static_cast<std::int32_t>(polygons[f][static_cast<std::size_t>(c)]);
    }
  }
  return mesh;
}

/// Builds a Surface_mesh from a mesh whose soup is a valid polygon mesh (manifold, oriented,
/// no repeated indices). Face i of the result is face i of `mesh`.
inline SurfaceMesh to_surface_mesh(const TriMesh& mesh) {
  SurfaceMesh sm;
  sm.reserve(static_cast<SurfaceMesh::size_type>(mesh.num_vertices()),
             static_cast<SurfaceMesh::size_type>(3 * mesh.num_faces() / 2),
             static_cast<SurfaceMesh::size_type>(mesh.num_faces()));
  std::vector<SurfaceMesh::Vertex_index> vs;
  vs.reserve(static_cast<std::size_t>(mesh.num_vertices()));
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    vs.push_back(sm.add_vertex(Point(mesh.vertices(i, 0), mesh.vertices(i, 1), mesh.vertices(i, 2))));
  }
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    sm.add_face(vs[static_cast<std::size_t>(mesh.faces(f, 0))], vs[static_cast<std::size_t>(mesh.faces(f, 1))],
                vs[static_cast<std::size_t>(mesh.faces(f, 2))]);
  }
  return sm;
}

/// Compact copy of a Surface_mesh (removed elements skipped).
inline TriMesh from_surface_mesh(const SurfaceMesh& sm) {
  TriMesh mesh;
  std::vector<std::int32_t> index(sm.num_vertices() + sm.number_of_removed_vertices(), -1);
  mesh.vertices.resize(static_cast<Eigen::Index>(sm.number_of_vertices()), 3);
  std::int32_t k = 0;
  for (auto v : sm.vertices()) {
    const Point& p = sm.point(v);
    mesh.vertices.row(k) << p.x(), p.y(), p.z();
    index[v.idx()] = k++;
  }
  mesh.faces.resize(static_cast<Eigen::Index>(sm.number_of_faces()), 3);
  Eigen::Index f = 0;
  for (auto face : sm.faces()) {
    int c = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(face), sm)) {
      if (c < 3) mesh.faces(f, c) = index[v.idx()];
      ++c;
    }
    ++f;
  }
  return mesh;
}

}  // namespace hopnav::mesh::detail
