// Combinatorial checks are counted here from the index arrays, because CGAL's halfedge structures
// cannot even represent the broken inputs (non-manifold edges, repeated indices) we must report.
// Geometric predicates (zero area, self-intersection) come from CGAL, in cgal_checks.cpp.
#include <algorithm>
#include <numeric>
#include <sstream>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/validate.hpp"
#include "union_find.hpp"

namespace hopnav::mesh {
namespace {


struct HalfEdge {
  std::uint64_t key;  // (min vertex << 32) | max vertex
  std::int64_t face;
  std::int32_t from;
  std::int32_t to;
};

template <class T>
void keep(std::vector<T>& list, const T& value, std::size_t max) {
  if (list.size() < max) list.push_back(value);
}

template <class T>
std::string list_text(const std::vector<T>& items) {
  std::ostringstream s;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) s << ", ";
    if constexpr (std::is_same_v<T, IndexPair>) {
      s << items[i][0] << "-" << items[i][1];
    } else {
      s << items[i];
    }
  }
  return s.str();
}

std::string plural(std::int64_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

MeshReport validate_mesh(const TriMesh& mesh, const ValidationOptions& options) {
  MeshReport r;
  const std::size_t max = options.max_examples;
  r.vertices = mesh.num_vertices();
  r.faces = mesh.num_faces();
  const auto nv = static_cast<std::size_t>(r.vertices);
  const auto nf = static_cast<std::size_t>(r.faces);

  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    if (!mesh.vertices.row(i).allFinite()) {
      ++r.non_finite_vertices;
      keep(r.first_non_finite_vertices, static_cast<std::int64_t>(i), max);
    }
  }
  std::vector<char> used(nv, 0);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) used[static_cast<std::size_t>(mesh.faces(f, c))] = 1;
  }
  r.unused_vertices = static_cast<std::int64_t>(std::count(used.begin(), used.end(), 0));

  // Half-edges sorted by undirected edge: each run of equal keys is one edge.
  std::vector<HalfEdge> half_edges;
  half_edges.reserve(3 * nf);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const std::int32_t a = mesh.faces(f, c);
      const std::int32_t b = mesh.faces(f, (c + 1) % 3);
      if (a == b) continue;  // a degenerate face; reported below
      const auto lo = static_cast<std::uint64_t>(std::min(a, b));
      const auto hi = static_cast<std::uint64_t>(std::max(a, b));
      half_edges.push_back({(lo << 32) | hi, f, a, b});
    }
  }
  std::sort(half_edges.begin(), half_edges.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key < y.key || (x.key == y.key && x.face < y.face);
  });

  detail::DisjointSets components(nf);
  // Corners (face, local vertex) of the same vertex joined across manifold edges form its fans.
  detail::DisjointSets corners(3 * nf);
  auto corner_of = [&mesh](std::int64_t face, std::int32_t vertex) {
    for (int c = 0; c < 3; ++c) {
      if (mesh.faces(face, c) == vertex) return 3 * face + c;
    }
    return std::int64_t{-1};
  };
  for (std::size_t i = 0; i < half_edges.size();) {
    std::size_t j = i + 1;
    while (j < half_edges.size() && half_edges[j].key == half_edges[i].key) ++j;
    const HalfEdge& e = half_edges[i];
    const IndexPair edge{std::min(e.from, e.to), std::max(e.from, e.to)};
    const std::size_t k = j - i;
    for (std::size_t t = i + 1; t < j; ++t) components.join(half_edges[i].face, half_edges[t].face);
    if (k == 1) {
      ++r.boundary_edges;
      keep(r.first_boundary_edges, edge, max);
    } else if (k == 2) {
      const HalfEdge& g = half_edges[i + 1];
      if (e.from == g.from) {
        ++r.inconsistent_edges;
        keep(r.first_inconsistent_edges, edge, max);
      }
      corners.join(corner_of(e.face, e.from), corner_of(g.face, e.from));
      corners.join(corner_of(e.face, e.to), corner_of(g.face, e.to));
    } else {
      ++r.non_manifold_edges;
      keep(r.first_non_manifold_edges, edge, max);
    }
    i = j;
  }

  // A vertex is manifold when all its corners form one fan.
  std::vector<std::int64_t> fan_of(nv, -1);
  std::vector<char> flagged(nv, 0);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const auto v = static_cast<std::size_t>(mesh.faces(f, c));
      const std::int64_t fan = corners.find(3 * f + c);
      if (fan_of[v] < 0) {
        fan_of[v] = fan;
      } else if (fan_of[v] != fan && !flagged[v]) {
        flagged[v] = 1;
        ++r.non_manifold_vertices;
        keep(r.first_non_manifold_vertices, static_cast<std::int64_t>(v), max);
      }
    }
  }
  std::sort(r.first_non_manifold_vertices.begin(), r.first_non_manifold_vertices.end());

  std::vector<std::int64_t> size(nf, 0);
  for (std::size_t f = 0; f < nf; ++f) ++size[static_cast<std::size_t>(components.find(static_cast<std::int64_t>(f)))];
  for (std::int64_t s : size) {
    if (s > 0) r.component_faces.push_back(s);
  }
  std::sort(r.component_faces.rbegin(), r.component_faces.rend());
  r.components = static_cast<std::int64_t>(r.component_faces.size());

  if (r.non_finite_vertices == 0) {
    r.first_degenerate_faces = detail::degenerate_faces(mesh, r.degenerate_faces, max);
    double volume6 = 0.0;
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      const Eigen::Vector3d p0 = mesh.vertices.row(mesh.faces(f, 0)).transpose();
      const Eigen::Vector3d p1 = mesh.vertices.row(mesh.faces(f, 1)).transpose();
      const Eigen::Vector3d p2 = mesh.vertices.row(mesh.faces(f, 2)).transpose();
      volume6 += p0.dot(p1.cross(p2));
    }
    r.signed_volume_m3 = volume6 / 6.0;
    if (options.check_self_intersections && r.faces > 0) {
      r.first_self_intersections = detail::self_intersecting_pairs(mesh, r.self_intersections, max);
    }
  }
  return r;
}

std::vector<std::string> MeshReport::problems() const {
  std::vector<std::string> p;
  if (faces == 0) p.push_back("no faces");
  if (non_finite_vertices > 0) {
    p.push_back(plural(non_finite_vertices, "vertex", "vertices") +
                " with non-finite coordinates (first: " + list_text(first_non_finite_vertices) + ")");
  }
  if (boundary_edges > 0) {
    p.push_back("open mesh: " + plural(boundary_edges, "boundary edge", "boundary edges") +
                " (first: " + list_text(first_boundary_edges) + ")");
  }
  if (non_manifold_edges > 0) {
    p.push_back("non-manifold: " +
                plural(non_manifold_edges, "edge shared by more than two faces",
                       "edges shared by more than two faces") +
                " (first: " + list_text(first_non_manifold_edges) + ")");
  }
  if (non_manifold_vertices > 0) {
    p.push_back("non-manifold: " +
                plural(non_manifold_vertices, "vertex joins", "vertices join") +
                " separate fans of faces (first: " + list_text(first_non_manifold_vertices) + ")");
  }
  if (degenerate_faces > 0) {
    p.push_back(plural(degenerate_faces, "degenerate face", "degenerate faces") +
                " (repeated vertex or zero area; first: " + list_text(first_degenerate_faces) + ")");
  }
  if (inconsistent_edges > 0) {
    p.push_back("inconsistent orientation: " +
                plural(inconsistent_edges, "edge is", "edges are") +
                " traversed the same way by both faces, i.e. flipped faces (first: " +
                list_text(first_inconsistent_edges) + ")");
  }
  if (components > 1) {
    std::ostringstream s;
    s << components << " disjoint components (faces:";
    for (std::size_t i = 0; i < component_faces.size() && i < 5; ++i) s << " " << component_faces[i];
    s << (component_faces.size() > 5 ? " ...)" : ")");
    p.push_back(s.str());
  }
  if (closed() && manifold() && oriented() && components == 1 && non_finite_vertices == 0 &&
      signed_volume_m3 <= 0.0) {
    std::ostringstream s;
    s << "faces point inward (signed volume " << signed_volume_m3 << " m^3)";
    p.push_back(s.str());
  }
  if (self_intersections > 0) {
    p.push_back(plural(self_intersections, "self-intersecting face pair", "self-intersecting face pairs") +
                " (first: " + list_text(first_self_intersections) + ")");
  }
  return p;
}

void require_usable(const MeshReport& report, const std::string& source) {
  const std::vector<std::string> problems = report.problems();
  if (problems.empty()) return;
  std::string text;
  for (const auto& p : problems) text += (text.empty() ? "" : "; ") + p;
  throw InputError(source, text + " (run with --repair to fix what can be fixed)");
}

}  // namespace hopnav::mesh
