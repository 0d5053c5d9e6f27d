// CGAL Surface_mesh_parameterization over a Seam_mesh: kept in this one file (CGAL dominates build time).
#include "hopnav/surface_features/parametrization.hpp"

// The Surface_mesh (and its graph traits) must be known before Seam_mesh is.
#include "hopnav/mesh/detail/cgal_mesh.hpp"
// clang-format off
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh_parameterization/ARAP_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/LSCM_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Mean_value_coordinates_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Square_border_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/parameterize.h>
#include <CGAL/boost/graph/Seam_mesh.h>
// clang-format on

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <numbers>
#include <queue>

#include "hopnav/core/error.hpp"

namespace hopnav::surface_features {

namespace {

using mesh::detail::SurfaceMesh;
using VD = SurfaceMesh::Vertex_index;
using HD = SurfaceMesh::Halfedge_index;
using ED = SurfaceMesh::Edge_index;
using FD = SurfaceMesh::Face_index;
using Point2 = mesh::detail::Kernel::Point_2;
using SeamEdges = SurfaceMesh::Property_map<ED, bool>;
using SeamVertices = SurfaceMesh::Property_map<VD, bool>;
using Seam = CGAL::Seam_mesh<SurfaceMesh, SeamEdges, SeamVertices>;
using SeamHalfedge = boost::graph_traits<Seam>::halfedge_descriptor;
using SeamVertex = boost::graph_traits<Seam>::vertex_descriptor;
using UvMap = SurfaceMesh::Property_map<HD, Point2>;
namespace SMP = CGAL::Surface_mesh_parameterization;

/// The shortest edge path from `from` to `to` (vertex indices). By hand: the seam must run along
/// edges, and CGAL's shortest-path classes compute geodesics across faces.
std::vector<int> edge_path(const mesh::TriMesh& m, const std::vector<std::vector<int>>& neighbours, int from, int to) {
  std::vector<double> dist(static_cast<std::size_t>(m.num_vertices()), std::numeric_limits<double>::infinity());
  std::vector<int> pred(dist.size(), -1);
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  dist[static_cast<std::size_t>(from)] = 0.0;
  queue.push({0.0, from});
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[static_cast<std::size_t>(v)]) continue;
    if (v == to) break;
    for (int w : neighbours[static_cast<std::size_t>(v)]) {
      const double nd = d + (m.vertices.row(v) - m.vertices.row(w)).norm();
      if (nd < dist[static_cast<std::size_t>(w)]) {
        dist[static_cast<std::size_t>(w)] = nd;
        pred[static_cast<std::size_t>(w)] = v;
        queue.push({nd, w});
      }
    }
  }
  std::vector<int> path;
  for (int v = to; v >= 0; v = pred[static_cast<std::size_t>(v)]) path.push_back(v);
  return path;
}

/// Corner uv scaled uniformly into [0, 1]², and the quality figures of the map.
void measure(const mesh::TriMesh& m, Parametrization& p) {
  Eigen::Vector2d lo = p.corner_uv.colwise().minCoeff().transpose(), hi = p.corner_uv.colwise().maxCoeff().transpose();
  const double scale = 1.0 / std::max((hi - lo).maxCoeff(), 1e-300);
  p.corner_uv = ((p.corner_uv.rowwise() - lo.transpose()) * scale).eval();
  const Eigen::Index nf = m.num_faces();
  Eigen::VectorXd area3(nf), area2(nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
    area3(f) = 0.5 * (b - a).cross(c - a).norm();
    const Eigen::Vector2d u0 = p.corner_uv.row(3 * f), u1 = p.corner_uv.row(3 * f + 1), u2 = p.corner_uv.row(3 * f + 2);
    area2(f) = 0.5 * ((u1 - u0)(0) * (u2 - u0)(1) - (u2 - u0)(0) * (u1 - u0)(1));
  }
  const double sign = (area2.array() > 0.0).count() >= nf / 2 ? 1.0 : -1.0;
  const double total3 = area3.sum(), total2 = area2.cwiseAbs().sum(), k = std::sqrt(total3 / total2);
  p.fill = total2;
  p.flipped = 0;
  double angle_sum = 0.0, weight = 0.0;
  p.angle_error_max_deg = p.conformal_mean = p.area_log2_mean = 0.0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    if (!(sign * area2(f) > 1e-14 * total2 / static_cast<double>(nf))) {
      ++p.flipped;
      continue;
    }
    const Eigen::Vector3d x[3] = {m.vertices.row(m.faces(f, 0)), m.vertices.row(m.faces(f, 1)), m.vertices.row(m.faces(f, 2))};
    const Eigen::Vector2d u[3] = {p.corner_uv.row(3 * f), p.corner_uv.row(3 * f + 1), p.corner_uv.row(3 * f + 2)};
    // Jacobian from the triangle's own 2-D frame to (scaled) uv.
    const Eigen::Vector3d e1 = x[1] - x[0], e2 = x[2] - x[0];
    const double l1 = e1.norm();
    Eigen::Matrix2d s, w;
    s << l1, e2.dot(e1) / l1, 0.0, e1.cross(e2).norm() / l1;
    w << k * (u[1] - u[0])(0), k * (u[2] - u[0])(0), sign * k * (u[1] - u[0])(1), sign * k * (u[2] - u[0])(1);
    const Eigen::Vector2d sv = Eigen::JacobiSVD<Eigen::Matrix2d>(w * s.inverse()).singularValues();
    p.conformal_mean += area3(f) * sv(0) / std::max(sv(1), 1e-300);
    p.area_log2_mean += area3(f) * std::abs(std::log2(std::max(sv(0) * sv(1), 1e-300)));
    weight += area3(f);
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d a = x[(c + 1) % 3] - x[c], b = x[(c + 2) % 3] - x[c];
      const Eigen::Vector2d ua = u[(c + 1) % 3] - u[c], ub = u[(c + 2) % 3] - u[c];
      const double a3 = std::atan2(a.cross(b).norm(), a.dot(b)), a2 = std::atan2(std::abs(ua(0) * ub(1) - ua(1) * ub(0)), ua.dot(ub));
      const double e = std::abs(a3 - a2) * 180.0 / std::numbers::pi;
      angle_sum += e;
      p.angle_error_max_deg = std::max(p.angle_error_max_deg, e);
    }
  }
  p.angle_error_mean_deg = angle_sum / (3.0 * static_cast<double>(nf - p.flipped));
  p.conformal_mean /= weight;
  p.area_log2_mean /= weight;
  // Global injectivity: texel centres covered by two triangles.
  constexpr int R = 1024;
  std::vector<std::uint8_t> count(static_cast<std::size_t>(R) * R, 0);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector2d u[3] = {p.corner_uv.row(3 * f) * R, p.corner_uv.row(3 * f + 1) * R, p.corner_uv.row(3 * f + 2) * R};
    const double o = (u[1] - u[0])(0) * (u[2] - u[0])(1) - (u[2] - u[0])(0) * (u[1] - u[0])(1);
    if (o == 0.0) continue;
    const int i0 = std::max(0, static_cast<int>(std::floor(std::min({u[0](0), u[1](0), u[2](0)}))));
    const int i1 = std::min(R - 1, static_cast<int>(std::ceil(std::max({u[0](0), u[1](0), u[2](0)}))));
    const int j0 = std::max(0, static_cast<int>(std::floor(std::min({u[0](1), u[1](1), u[2](1)}))));
    const int j1 = std::min(R - 1, static_cast<int>(std::ceil(std::max({u[0](1), u[1](1), u[2](1)}))));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d q(i + 0.5, j + 0.5);
        bool in = true;
        for (int e = 0; e < 3 && in; ++e) {
          const Eigen::Vector2d a = u[e], b = u[(e + 1) % 3];
          const double c = (b - a)(0) * (q - a)(1) - (b - a)(1) * (q - a)(0);
          in = o > 0.0 ? c > 0.0 : c < 0.0;
        }
        auto& n = count[static_cast<std::size_t>(j) * R + static_cast<std::size_t>(i)];
        if (in && n < 255) ++n;
      }
    }
  }
  std::size_t covered = 0, twice = 0;
  for (auto n : count) {
    covered += n > 0;
    twice += n > 1;
  }
  p.overlap = covered ? static_cast<double>(twice) / static_cast<double>(covered) : 0.0;
}

bool run(const mesh::TriMesh& m, SurfaceMesh& sm, Seam& seam, SeamHalfedge border, UvMap uv, ParametrizationMethod method,
         Parametrization& p) {
  SMP::Error_code err = SMP::OK;
  switch (method) {
    case ParametrizationMethod::arap: err = SMP::parameterize(seam, SMP::ARAP_parameterizer_3<Seam>(), border, uv); break;
    case ParametrizationMethod::lscm: err = SMP::parameterize(seam, SMP::LSCM_parameterizer_3<Seam>(), border, uv); break;
    case ParametrizationMethod::mean_value_square:
      err = SMP::parameterize(
          seam, SMP::Mean_value_coordinates_parameterizer_3<Seam, SMP::Square_border_arc_length_parameterizer_3<Seam>>(), border, uv);
      break;
  }
  if (err != SMP::OK) return false;
  p.corner_uv.resize(3 * m.num_faces(), 2);
  for (FD f : sm.faces()) {
    const auto fi = static_cast<Eigen::Index>(f.idx());
    for (HD h : CGAL::halfedges_around_face(sm.halfedge(f), sm)) {
      const auto v = static_cast<std::int32_t>(sm.target(h).idx());
      const SeamVertex sv = target(SeamHalfedge(h), seam);  // the corner on this face's side of the seam
      const Point2 q = get(uv, HD(sv));
      for (int c = 0; c < 3; ++c) {
        if (m.faces(fi, c) == v) p.corner_uv.row(3 * fi + c) << q.x(), q.y();
      }
    }
  }
  measure(m, p);
  return p.flipped == 0 && p.overlap == 0.0;
}

const char* name_of(ParametrizationMethod method) {
  switch (method) {
    case ParametrizationMethod::arap: return "arap";
    case ParametrizationMethod::lscm: return "lscm";
    case ParametrizationMethod::mean_value_square: return "mean-value-square";
  }
  return "?";
}

}  // namespace

Parametrization parametrize(const mesh::TriMesh& m, const ParametrizationOptions& options) {
  SurfaceMesh sm = mesh::detail::to_surface_mesh(m);
  const long euler = static_cast<long>(sm.number_of_vertices()) - static_cast<long>(sm.number_of_edges()) + static_cast<long>(sm.number_of_faces());
  if (sm.number_of_faces() != static_cast<SurfaceMesh::size_type>(m.num_faces()) || !CGAL::is_closed(sm) || euler != 2) {
    throw InputError("parametrization", "needs a closed, manifold surface of genus 0");
  }
  // Cut: the two extreme vertices along the longest principal axis.
  const Eigen::RowVector3d centre = m.vertices.colwise().mean();
  const Eigen::MatrixX3d d = m.vertices.rowwise() - centre;
  const Eigen::Vector3d axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(d.transpose() * d).eigenvectors().col(2);
  Eigen::Index lo = 0, hi = 0;
  const Eigen::VectorXd along = d * axis;
  along.minCoeff(&lo);
  along.maxCoeff(&hi);
  std::vector<std::vector<int>> neighbours(static_cast<std::size_t>(m.num_vertices()));
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) neighbours[static_cast<std::size_t>(m.faces(f, c))].push_back(m.faces(f, (c + 1) % 3));
  }
  const std::vector<int> path = edge_path(m, neighbours, static_cast<int>(lo), static_cast<int>(hi));
  SeamEdges seam_edges = sm.add_property_map<ED, bool>("e:hopnav_seam", false).first;
  SeamVertices seam_vertices = sm.add_property_map<VD, bool>("v:hopnav_seam", false).first;
  Seam seam(sm, seam_edges, seam_vertices);
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    if (!seam.add_seam(VD(static_cast<SurfaceMesh::size_type>(path[k])), VD(static_cast<SurfaceMesh::size_type>(path[k + 1])))) {
      throw InternalError("parametrization: could not mark the seam");
    }
  }
  // Keep the Seam_mesh halfedge type: converting it to the Surface_mesh's drops the seam flag.
  const SeamHalfedge border = CGAL::Polygon_mesh_processing::longest_border(seam).first;
  UvMap uv = sm.add_property_map<HD, Point2>("h:hopnav_uv").first;
  Parametrization p;
  p.seam_edges = static_cast<int>(path.size()) - 1;
  bool ok = run(m, sm, seam, border, uv, options.method, p);
  p.method = name_of(options.method);
  if (!ok && options.fallback && options.method != ParametrizationMethod::mean_value_square) {
    ok = run(m, sm, seam, border, uv, ParametrizationMethod::mean_value_square, p);
    p.method = name_of(ParametrizationMethod::mean_value_square);
  }
  if (!ok) throw InternalError("parametrization: no method gave a map without flipped or overlapping triangles");
  p.vertex_uv.resize(m.num_vertices(), 2);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) p.vertex_uv.row(m.faces(f, c)) = p.corner_uv.row(3 * f + c);
  }
  return p;
}

}  // namespace hopnav::surface_features
