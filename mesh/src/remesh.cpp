#include "hopnav/mesh/remesh.hpp"

// GCC 12 flags Eigen 4x4 temporaries inside CGAL's Garland-Heckbert quadrics as maybe-uninitialized
// after inlining (a known false positive; the warning is raised in this file, not the header).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <CGAL/Polygon_mesh_processing/compute_normal.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_plane_policies.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/subdivision_method_3.h>

#include <limits>
#include <unordered_map>
#include <vector>

#include "hopnav/mesh/detail/cgal_mesh.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/mesh/validate.hpp"

namespace hopnav::mesh {

namespace PMP = CGAL::Polygon_mesh_processing;
namespace SMS = CGAL::Surface_mesh_simplification;
using detail::Kernel;
using detail::Point;
using detail::SurfaceMesh;

namespace {

void require_closed_manifold(const TriMesh& mesh, const char* what) {
  ValidationOptions options;
  options.check_self_intersections = false;
  const MeshReport report = validate_mesh(mesh, options);
  if (!report.closed() || !report.manifold() || !report.oriented() || report.degenerate_faces > 0) {
    throw InputError("", std::string(what) + " needs a closed, manifold, consistently oriented mesh "
                     "without degenerate faces (run with --repair first)");
  }
}

}  // namespace

TriMesh simplify_mesh(const TriMesh& mesh, std::int64_t target_faces) {
  if (target_faces < 4) throw InputError("--simplify", "target face count must be at least 4");
  if (target_faces > mesh.num_faces()) {
    throw InputError("--simplify", "target " + std::to_string(target_faces) +
                                       " is above the current face count " + std::to_string(mesh.num_faces()));
  }
  require_closed_manifold(mesh, "simplification");
  SurfaceMesh sm = detail::to_surface_mesh(mesh);
  // On a closed triangle mesh E = 3F/2, and the stop predicate counts edges.
  const auto target_edges = static_cast<std::size_t>(3 * target_faces / 2);
  using GH = SMS::GarlandHeckbert_plane_policies<SurfaceMesh, Kernel>;
  GH policies(sm);
  SMS::Count_stop_predicate<SurfaceMesh> stop(target_edges);
  SMS::Bounded_normal_change_filter<> filter;
  SMS::edge_collapse(sm, stop,
                     CGAL::parameters::get_cost(policies.get_cost())
                         .get_placement(policies.get_placement())
                         .filter(filter));
  sm.collect_garbage();
  return detail::from_surface_mesh(sm);
}

namespace {

/// One midpoint step. By hand: CGAL's subdivision methods all smooth (Loop, sqrt3, Catmull-Clark).
TriMesh midpoint_subdivision(const TriMesh& m) {
  std::unordered_map<std::uint64_t, std::int32_t> midpoint;
  TriMesh out;
  std::vector<Eigen::RowVector3d> added;
  auto node = [&](std::int32_t a, std::int32_t b) {
    const auto key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
    const auto [it, fresh] = midpoint.try_emplace(key, static_cast<std::int32_t>(m.num_vertices() + static_cast<Eigen::Index>(added.size())));
    if (fresh) added.push_back(0.5 * (m.vertices.row(a) + m.vertices.row(b)));
    return it->second;
  };
  out.faces.resize(4 * m.num_faces(), 3);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const std::int32_t a = m.faces(f, 0), b = m.faces(f, 1), c = m.faces(f, 2);
    const std::int32_t ab = node(a, b), bc = node(b, c), ca = node(c, a);
    out.faces.row(4 * f) << a, ab, ca;
    out.faces.row(4 * f + 1) << ab, b, bc;
    out.faces.row(4 * f + 2) << ca, bc, c;
    out.faces.row(4 * f + 3) << ab, bc, ca;
  }
  out.vertices.resize(m.num_vertices() + static_cast<Eigen::Index>(added.size()), 3);
  out.vertices.topRows(m.num_vertices()) = m.vertices;
  for (std::size_t k = 0; k < added.size(); ++k) out.vertices.row(m.num_vertices() + static_cast<Eigen::Index>(k)) = added[k];
  return out;
}

}  // namespace

TriMesh subdivide_mesh(const TriMesh& mesh, const SubdivideOptions& options) {
  if (options.levels < 0 || options.levels > 8) throw InputError("--subdivide", "levels must be in 0..8");
  if (!(options.roughness_m >= 0.0)) throw InputError("--roughness", "must be non-negative");
  require_closed_manifold(mesh, "subdivision");
  SurfaceMesh sm = detail::to_surface_mesh(mesh);
  double amplitude = options.roughness_m;
  for (int level = 1; level <= options.levels; ++level) {
    const std::size_t old_vertices = sm.number_of_vertices();
    if (options.smooth) {
      CGAL::Subdivision_method_3::Loop_subdivision(sm, CGAL::parameters::number_of_iterations(1));
    } else {
      sm = detail::to_surface_mesh(midpoint_subdivision(detail::from_surface_mesh(sm)));
    }
    if (amplitude > 0.0) {
      auto normals = sm.add_property_map<SurfaceMesh::Vertex_index, Kernel::Vector_3>("v:hopnav_normal").first;
      PMP::compute_vertex_normals(sm, normals);
      // Midpoint displacement: only vertices new at this level move, each by its own stream.
      std::vector<std::pair<SurfaceMesh::Vertex_index, Kernel::Vector_3>> moves;
      for (auto v : sm.vertices()) {
        if (v.idx() < old_vertices) continue;
        double shortest = std::numeric_limits<double>::max();
        for (auto h : CGAL::halfedges_around_target(sm.halfedge(v), sm)) {
          shortest = std::min(shortest, std::sqrt(CGAL::squared_distance(sm.point(sm.source(h)), sm.point(v))));
        }
        core::Rng rng(options.seed, (static_cast<std::uint64_t>(level) << 40) ^ v.idx());
        const double cap = 0.25 * shortest;
        const double d = std::clamp(amplitude * rng.normal(), -cap, cap);
        moves.emplace_back(v, normals[v] * d);
      }
      for (const auto& [v, offset] : moves) sm.point(v) = sm.point(v) + offset;
      sm.remove_property_map(normals);
    }
    amplitude *= options.decay;
  }
  return detail::from_surface_mesh(sm);
}

}  // namespace hopnav::mesh
