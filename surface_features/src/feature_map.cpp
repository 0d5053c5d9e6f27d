#include "hopnav/surface_features/feature_map.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>

#include "hopnav/core/error.hpp"
#include "hopnav/dynamics/hop.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/surface_features/body.hpp"
#include "hopnav/surface_features/geodesics.hpp"

namespace hopnav::surface_features {

namespace {

/// Where states sit on the surface: closest points, their faces and barycentric weights.
struct Locations {
  Points3 points;
  Eigen::VectorXi faces;
  Eigen::MatrixX3d bary;
};

Locations vertex_locations(const mesh::TriMesh& m) {
  Locations l;
  l.points = m.vertices;
  l.faces = Eigen::VectorXi::Constant(m.num_vertices(), -1);
  l.bary = Eigen::MatrixX3d::Zero(m.num_vertices(), 3);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const auto v = m.faces(f, c);
      if (l.faces(v) < 0) {
        l.faces(v) = static_cast<int>(f);
        l.bary(v, c) = 1.0;
      }
    }
  }
  if ((l.faces.array() < 0).any()) throw InputError("features", "the mesh has vertices without faces");
  return l;
}

std::vector<std::array<int, 3>> exponents_up_to(int degree, int dims) {
  std::vector<std::array<int, 3>> e;
  for (int d = 1; d <= degree; ++d) {
    for (int a = d; a >= 0; --a) {
      for (int b = d - a; b >= 0; --b) {
        if (dims == 2 && d - a - b != 0) continue;
        e.push_back({a, b, d - a - b});
      }
    }
  }
  return e;
}

int parse_int(const std::string& text, const std::string& term) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < 1) {
    throw InputError("features", "'" + term + "': expected a positive integer after ':'");
  }
  return value;
}

/// Splits on '+' at parenthesis depth 0.
std::vector<std::string> split_terms(const std::string& spec) {
  std::vector<std::string> out;
  int depth = 0;
  std::string cur;
  for (char c : spec) {
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (depth < 0) throw InputError("features", "unbalanced ')' in '" + spec + "'");
    if (c == '+' && depth == 0) {
      out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  if (depth != 0) throw InputError("features", "unbalanced '(' in '" + spec + "'");
  out.push_back(cur);
  for (const auto& t : out) {
    if (t.empty()) throw InputError("features", "empty term in '" + spec + "'");
  }
  return out;
}

}  // namespace

struct FeatureMap::Term {
  enum class Kind { vertex, corner, xyz, euclid, pca } kind = Kind::vertex;
  Eigen::MatrixXd vertex_values;                 // vertex: raw values per vertex; corner: per face corner (row 3f + k)
  std::vector<std::array<int, 3>> exponents;     // xyz
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double scale = 1.0;
  std::vector<Site> sites;                       // euclid
  std::unique_ptr<FeatureMap> inner;             // pca
  Eigen::RowVectorXd mean;
  Eigen::MatrixXd components;
  Eigen::RowVectorXd lo, span;                   // normalization to [0, 1]
  std::vector<std::string> names;
  bool unit = false;  // already in [0, 1] and meant as is (geodesic-kernel): no normalization

  [[nodiscard]] Eigen::Index cols() const { return static_cast<Eigen::Index>(names.size()); }
  [[nodiscard]] Eigen::MatrixXd raw(const Locations& l, const mesh::TriMesh& m) const;
  /// raw() written into `out` (points × cols()), e.g. the term's columns of the feature matrix.
  void raw_into(const Locations& l, const mesh::TriMesh& m, Eigen::Ref<Eigen::MatrixXd> out) const;
};

struct FeatureMap::Impl {
  std::string spec;
  const SurfaceData* data = nullptr;
  const raycast::Scene* scene = nullptr;
  std::shared_ptr<const void> owner;  // keeps data and scene alive when the map was made from a Body
  std::vector<Term> terms;
  std::vector<std::string> names;
  Locations vertices;

  [[nodiscard]] Eigen::MatrixXd evaluate(const Locations& l) const {
    Eigen::Index cols = 1;
    for (const Term& t : terms) cols += t.cols();
    Eigen::MatrixXd out(l.points.rows(), cols);
    out.col(0).setOnes();
    Eigen::Index c = 1;
    for (const Term& t : terms) {
      // In place (since 0.17): a temporary of a wide term's size cost its allocation's page
      // faults and one more pass over it (perf, geodesic-kernel:512:4 on Itokawa: ~30 % of the
      // featurization in the kernel's page handling).
      auto term = out.middleCols(c, t.cols());
      t.raw_into(l, data->mesh, term);
      term = ((term.rowwise() - t.lo).array().rowwise() / t.span.array()).cwiseMax(0.0).cwiseMin(1.0).matrix();
      c += t.cols();
    }
    return out;
  }
};

Eigen::MatrixXd FeatureMap::Term::raw(const Locations& l, const mesh::TriMesh& m) const {
  Eigen::MatrixXd out(l.points.rows(), cols());
  raw_into(l, m, out);
  return out;
}

void FeatureMap::Term::raw_into(const Locations& l, const mesh::TriMesh& m, Eigen::Ref<Eigen::MatrixXd> out) const {
  const Eigen::Index n = l.points.rows();
  // Barycentric interpolation of per-vertex (or per-corner) rows. Why row-major copies and row
  // blocks (since 0.17): a row of a column-major matrix is one cache line per column, so a wide
  // term (geodesic-kernel:512, 513 columns) cost four cache misses per column and row (measured:
  // ~5 s of a 500k-hop Itokawa train). The sums are the same, in the same order, as before. A
  // few points (a policy's decision) read the rows where they are: the copy pays only for
  // batches of more points than a quarter of the rows.
  auto interpolate = [&](auto&& corner_row) {
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    if (4 * n < vertex_values.rows()) {
      tbb::parallel_for(Eigen::Index{0}, n, [&](Eigen::Index i) {
        out.row(i) = l.bary(i, 0) * vertex_values.row(corner_row(i, 0)) + l.bary(i, 1) * vertex_values.row(corner_row(i, 1)) +
                     l.bary(i, 2) * vertex_values.row(corner_row(i, 2));
      });
      return;
    }
    const RowMajor values = vertex_values;
    constexpr Eigen::Index kRows = 64;
    tbb::parallel_for(Eigen::Index{0}, (n + kRows - 1) / kRows, [&](Eigen::Index b) {
      const Eigen::Index r0 = b * kRows, len = std::min(kRows, n - r0);
      RowMajor block(len, cols());
      for (Eigen::Index i = 0; i < len; ++i) {
        const Eigen::Index q = r0 + i;
        block.row(i) = l.bary(q, 0) * values.row(corner_row(q, 0)) + l.bary(q, 1) * values.row(corner_row(q, 1)) +
                       l.bary(q, 2) * values.row(corner_row(q, 2));
      }
      out.middleRows(r0, len) = block;
    });
  };
  switch (kind) {
    case Kind::vertex:
      interpolate([&](Eigen::Index i, int k) { return static_cast<Eigen::Index>(m.faces(l.faces(i), k)); });
      break;
    case Kind::corner:
      interpolate([&](Eigen::Index i, int k) { return 3 * static_cast<Eigen::Index>(l.faces(i)) + k; });
      break;
    case Kind::xyz:
      tbb::parallel_for(Eigen::Index{0}, n, [&](Eigen::Index i) {
        const Eigen::Vector3d p = (l.points.row(i).transpose() - centre) / scale;
        // Power tables instead of std::pow per term.
        int degree = 0;
        for (const auto& e : exponents) degree = std::max(degree, e[0] + e[1] + e[2]);
        std::vector<double> px(static_cast<std::size_t>(degree) + 1, 1.0), py = px, pz = px;
        for (std::size_t k = 1; k < px.size(); ++k) {
          px[k] = px[k - 1] * p(0);
          py[k] = py[k - 1] * p(1);
          pz[k] = pz[k - 1] * p(2);
        }
        for (std::size_t q = 0; q < exponents.size(); ++q) {
          const auto& e = exponents[q];
          out(i, static_cast<Eigen::Index>(q)) = px[static_cast<std::size_t>(e[0])] * py[static_cast<std::size_t>(e[1])] * pz[static_cast<std::size_t>(e[2])];
        }
      });
      break;
    case Kind::euclid:
      tbb::parallel_for(Eigen::Index{0}, n, [&](Eigen::Index i) {
        for (std::size_t s = 0; s < sites.size(); ++s) {
          const double d = (l.points.row(i).transpose() - sites[s].centre).norm(), rho = sites[s].radius_m;
          const auto c = static_cast<Eigen::Index>(4 * s);
          out(i, c) = d;
          out(i, c + 1) = std::exp(-d / rho);
          out(i, c + 2) = d <= rho ? 1.0 : 0.0;
          out(i, c + 3) = 1.0 / (1.0 + d / rho);
        }
      });
      break;
    case Kind::pca: {
      const Eigen::MatrixXd f = inner->impl_->evaluate(l).rightCols(inner->size() - 1);
      out = (f.rowwise() - mean) * components;
      break;
    }
  }
}

namespace {

/// The four distance features of each site from per-vertex distances (geodesic-sites).
Eigen::MatrixXd site_features(const std::vector<Eigen::VectorXd>& distances, const std::vector<Site>& sites) {
  const Eigen::Index n = distances.empty() ? 0 : distances[0].size();
  Eigen::MatrixXd v(n, static_cast<Eigen::Index>(4 * sites.size()));
  for (std::size_t s = 0; s < sites.size(); ++s) {
    const Eigen::ArrayXd d = distances[s].array();
    const double rho = sites[s].radius_m;
    const auto c = static_cast<Eigen::Index>(4 * s);
    v.col(c) = d.matrix();
    v.col(c + 1) = (-d / rho).exp().matrix();
    v.col(c + 2) = (d <= rho).cast<double>().matrix();
    v.col(c + 3) = (1.0 / (1.0 + d / rho)).matrix();
  }
  return v;
}

/// The bearing features of each site (geodesic-bearing): with β the angle, in a vertex's launch
/// frame, from the heading reference e1 to the direction of steepest descent of the site's
/// geodesic distance (the way to the site along the surface): cos β, sin β, each alone, times
/// exp(−d / 4ρ) and times d / d_max. A hop's heading ψ is measured from the same e1, so
/// cos(ψ − β) = cos ψ cos β + sin ψ sin β is linear in these: one parameter vector per action
/// can say "toward the site", near and far.
Eigen::MatrixXd bearing_features(const mesh::TriMesh& m, const Points3& normals, const Eigen::Vector3d& axis,
                                 const std::vector<Eigen::VectorXd>& distances, const std::vector<Site>& sites) {
  const Eigen::Index n = m.num_vertices();
  Eigen::MatrixXd v(n, static_cast<Eigen::Index>(6 * sites.size()));
  // The launch frame at each vertex (the simulator's rule, on the area-weighted normals).
  Points3 e1(n, 3), e2(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const dynamics::LaunchFrame f = dynamics::launch_frame(normals.row(i).transpose(), axis);
    e1.row(i) = f.e1.transpose();
    e2.row(i) = f.e2.transpose();
  }
  for (std::size_t s = 0; s < sites.size(); ++s) {
    const Eigen::VectorXd& d = distances[s];
    // Area-weighted per-face gradients ∇d = Σ d_v (n̂ × e_v) / 2A, gathered at the vertices.
    Points3 grad = Points3::Zero(n, 3);
    for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
      const int i = m.faces(f, 0), j = m.faces(f, 1), k = m.faces(f, 2);
      const Eigen::Vector3d pi = m.vertices.row(i), pj = m.vertices.row(j), pk = m.vertices.row(k);
      const Eigen::Vector3d nn = (pj - pi).cross(pk - pi);
      const double twice_area = nn.norm();
      if (twice_area <= 0.0) continue;
      const Eigen::Vector3d nh = nn / twice_area;
      const Eigen::Vector3d g = (d(i) * nh.cross(pk - pj) + d(j) * nh.cross(pi - pk) + d(k) * nh.cross(pj - pi)) / twice_area;
      for (const int q : {i, j, k}) grad.row(q) += (0.5 * twice_area) * g.transpose();
    }
    const double rho = sites[s].radius_m, d_max = std::max(d.maxCoeff(), 1e-9);
    const auto c = static_cast<Eigen::Index>(6 * s);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d nv = normals.row(i).transpose();
      Eigen::Vector3d t = -grad.row(i).transpose();
      t -= t.dot(nv) * nv;
      const double len = t.norm();
      const double cb = len > 1e-12 ? t.dot(e1.row(i).transpose()) / len : 0.0, sb = len > 1e-12 ? t.dot(e2.row(i).transpose()) / len : 0.0;
      const double near = std::exp(-d(i) / (4.0 * rho)), far = d(i) / d_max;
      v.row(i).segment(c, 6) << cb, sb, cb * near, sb * near, cb * far, sb * far;
    }
  }
  return v;
}

std::vector<std::string> indexed(const std::string& base, Eigen::Index count) {
  std::vector<std::string> out;
  for (Eigen::Index k = 0; k < count; ++k) out.push_back(base + "[" + std::to_string(k) + "]");
  return out;
}

std::vector<std::string> site_names(const std::string& base, std::size_t sites) {
  std::vector<std::string> out;
  for (std::size_t s = 0; s < sites; ++s) {
    for (const char* kind : {"distance", "exp", "inside", "inverse"}) out.push_back(base + "[" + std::to_string(s) + "]." + kind);
  }
  return out;
}

}  // namespace

FeatureMap::FeatureMap(const std::string& spec, const SurfaceData& data, const raycast::Scene& scene, const std::vector<Site>& sites,
                       const Eigen::Vector3d& heading_axis)
    : FeatureMap(spec, data, scene, sites, heading_axis, DistancesFrom{}) {}

/// What the feature families see while a map is built, and one builder per family.
struct FeatureMap::Builder {
  const SurfaceData& data;
  const raycast::Scene& scene;
  const std::vector<Site>& sites;  // as given (a pca term's inner map gets them again)
  const Eigen::Vector3d& heading_axis;
  const DistancesFrom& distances_from;
  std::vector<Site> snapped;  // the sites' centres on the surface
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double reach = 0.0;
  std::unique_ptr<GeodesicSolver> geodesics;
  std::vector<Eigen::VectorXd> distances;  // per site, per vertex; computed once when a family needs them

  /// Heat-method distances from each site (its nearest vertex) to every vertex.
  const std::vector<Eigen::VectorXd>& site_distances() {
    if (distances.empty()) {
      const mesh::TriMesh& m = data.mesh;
      if (!distances_from) geodesics = std::make_unique<GeodesicSolver>(m);
      for (const Site& site : snapped) {
        const auto c = scene.closest_point(site.centre);
        Eigen::Index corner = 0;
        c->barycentric.maxCoeff(&corner);
        const std::int32_t source = m.faces(c->face, corner);
        distances.push_back(distances_from ? distances_from(source) : geodesics->distances_from(source));
      }
    }
    return distances;
  }

  void xyz_monomials(Term& t, const std::string& text, const std::string& arg) {
    t.kind = Term::Kind::xyz;
    t.exponents = exponents_up_to(parse_int(arg, text), 3);
    t.centre = centre;
    t.scale = reach;
    for (const auto& e : t.exponents) t.names.push_back("x^" + std::to_string(e[0]) + " y^" + std::to_string(e[1]) + " z^" + std::to_string(e[2]));
  }

  void euclid_sites(Term& t, const std::string& text, const std::string& /*arg*/) {
    if (snapped.empty()) throw InputError("features", "'" + text + "' needs goal or hazard sites");
    t.kind = Term::Kind::euclid;
    t.sites = snapped;
    t.names = site_names("euclid", snapped.size());
  }

  void geodesic_sites(Term& t, const std::string& text, const std::string& /*arg*/) {
    if (snapped.empty()) throw InputError("features", "'" + text + "' needs goal or hazard sites");
    t.vertex_values = site_features(site_distances(), snapped);
    t.names = site_names("geodesic", snapped.size());
  }

  /// geodesic-kernel:M[:R] — a partition of unity over M centres on the surface, for the kernel
  /// averager (docs/learning.md): the centres by farthest-point sampling in heat-method geodesic
  /// distance, seeded at the sites (their nearest vertices, so goals and hazards are resolved),
  /// then at vertex 0; per vertex w_c = exp(−(d_c/h)²) over the centres within 3h, normalized to
  /// sum 1, h the covering radius (the largest distance from a vertex to its nearest centre).
  /// With R > 1 the sampling is R times finer near the sites: a vertex's distance to its nearest
  /// centre counts (1 + (R − 1) g) times, g = max over sites of exp(−(max(0, d_s − r_s)/r_s)²) (1
  /// inside a site, fading over one site radius beyond its rim), and h is local: the covering
  /// radius of the vertex's nearest centre's cell, so that coarse centres far off do not blur the
  /// fine ones (a balloon bandwidth). What a goal beside hazards needs: the risk scenario's 20 m
  /// between the goal's rim and the hazards' is below the uniform spacing of 256 centres on Itokawa.
  /// Barycentric interpolation keeps the sum at 1 anywhere on the surface; the term is not
  /// rescaled to [0, 1] (FeatureMap's normalization would break the sum).
  void geodesic_kernel(Term& t, const std::string& text, const std::string& arg) {
    const mesh::TriMesh& m = data.mesh;
    const Eigen::Index nv = m.num_vertices();
    const std::size_t colon = arg.find(':');
    const int count = parse_int(arg.substr(0, colon), text);
    const int refine = colon == std::string::npos ? 1 : parse_int(arg.substr(colon + 1), text);
    if (count > nv) throw InputError("features", "'" + text + "': more centres than the mesh has vertices");
    if (refine > 1 && snapped.empty()) throw InputError("features", "'" + text + "': refinement near the sites needs goal or hazard sites");
    if (!distances_from && !geodesics) geodesics = std::make_unique<GeodesicSolver>(m);
    auto from = [&](std::int32_t v) { return distances_from ? distances_from(v) : geodesics->distances_from(v); };
    // How many times finer than elsewhere the sampling is at each vertex (1: uniform).
    Eigen::VectorXd fine = Eigen::VectorXd::Ones(nv);
    if (refine > 1) {
      const std::vector<Eigen::VectorXd>& ds = site_distances();
      Eigen::VectorXd g = Eigen::VectorXd::Zero(nv);
      for (std::size_t k = 0; k < snapped.size(); ++k) {
        const double r = std::max(snapped[k].radius_m, 1e-12);
        g = g.cwiseMax(((ds[k].array() - r).max(0.0) / r).square().unaryExpr([](double x) { return std::exp(-x); }).matrix());
      }
      fine = (1.0 + (refine - 1.0) * g.array()).matrix();
    }
    std::vector<std::int32_t> seeds;
    for (const Site& site : snapped) {
      Eigen::Index v = 0;
      (m.vertices.rowwise() - site.centre.transpose()).rowwise().squaredNorm().minCoeff(&v);
      if (std::find(seeds.begin(), seeds.end(), static_cast<std::int32_t>(v)) == seeds.end()) seeds.push_back(static_cast<std::int32_t>(v));
    }
    if (seeds.empty()) seeds.push_back(0);
    Eigen::MatrixXd d(nv, count);
    Eigen::VectorXd nearest = Eigen::VectorXd::Constant(nv, std::numeric_limits<double>::infinity());
    Eigen::VectorXi owner = Eigen::VectorXi::Zero(nv);  // each vertex's nearest centre
    for (int c = 0; c < count; ++c) {
      std::int32_t v = 0;
      if (c < static_cast<int>(seeds.size())) {
        v = seeds[static_cast<std::size_t>(c)];
      } else {
        Eigen::Index far = 0;
        nearest.cwiseProduct(fine).maxCoeff(&far);
        v = static_cast<std::int32_t>(far);
      }
      d.col(c) = from(v);
      for (Eigen::Index i = 0; i < nv; ++i) {
        if (d(i, c) < nearest(i)) {
          nearest(i) = d(i, c);
          owner(i) = c;
        }
      }
    }
    // The bandwidth at each vertex: global, or its nearest centre's covering radius.
    Eigen::VectorXd h = Eigen::VectorXd::Constant(nv, std::max(nearest.maxCoeff(), 1e-12));
    if (refine > 1) {
      Eigen::VectorXd cell = Eigen::VectorXd::Zero(count);
      for (Eigen::Index i = 0; i < nv; ++i) cell(owner(i)) = std::max(cell(owner(i)), nearest(i));
      for (Eigen::Index i = 0; i < nv; ++i) h(i) = std::max(cell(owner(i)), 1e-12);
    }
    t.vertex_values = Eigen::MatrixXd::Zero(nv, count);
    tbb::parallel_for(Eigen::Index{0}, nv, [&](Eigen::Index i) {
      double sum = 0.0;
      for (int c = 0; c < count; ++c) {
        const double x = d(i, c) / h(i);
        if (x < 3.0) sum += (t.vertex_values(i, c) = std::exp(-x * x));
      }
      t.vertex_values.row(i) /= sum;  // > 0: the nearest centre lies within h
    });
    t.unit = true;
    t.names = indexed("kernel", count);
  }

  void geodesic_bearing(Term& t, const std::string& text, const std::string& arg) {
    if (snapped.empty()) throw InputError("features", "'" + text + "' needs goal or hazard sites");
    // geodesic-bearing:N: only the first N sites (a scenario lists its goals first).
    const std::size_t count = arg.empty() ? snapped.size() : static_cast<std::size_t>(parse_int(arg, text));
    if (count < 1 || count > snapped.size()) throw InputError("features", "'" + text + "': there are " + std::to_string(snapped.size()) + " sites");
    const std::vector<Site> chosen(snapped.begin(), snapped.begin() + static_cast<std::ptrdiff_t>(count));
    const std::vector<Eigen::VectorXd>& all = site_distances();
    const std::vector<Eigen::VectorXd> d(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(count));
    t.vertex_values = bearing_features(data.mesh, data.slope.normal, heading_axis, d, chosen);
    for (std::size_t q = 0; q < chosen.size(); ++q) {
      for (const char* kind : {"cos", "sin", "cos_near", "sin_near", "cos_far", "sin_far"}) {
        t.names.push_back("bearing[" + std::to_string(q) + "]." + kind);
      }
    }
  }

  void uv_monomials(Term& t, const std::string& text, const std::string& arg) {
    // Per face corner: across the seam a vertex has one uv per side, and a face must use its own.
    const mesh::TriMesh& m = data.mesh;
    const Eigen::MatrixX2d& uv = data.parametrization.corner_uv;
    if (data.uv.rows() != m.num_vertices() || uv.rows() != 3 * m.num_faces()) {
      throw InputError("features", "'" + text + "' needs the surface parametrization (uv)");
    }
    const auto e = exponents_up_to(parse_int(arg, text), 2);
    t.kind = Term::Kind::corner;
    t.vertex_values.resize(uv.rows(), static_cast<Eigen::Index>(e.size()));
    for (std::size_t q = 0; q < e.size(); ++q) {
      t.vertex_values.col(static_cast<Eigen::Index>(q)) = (uv.col(0).array().pow(e[q][0]) * uv.col(1).array().pow(e[q][1])).matrix();
      t.names.push_back("u^" + std::to_string(e[q][0]) + " v^" + std::to_string(e[q][1]));
    }
  }

  void laplacian(Term& t, const std::string& text, const std::string& arg) {
    const int count = parse_int(arg, text);
    if (count + 1 > data.spectral.eigenfunctions.cols()) {
      throw InputError("features", "'" + text + "' needs " + std::to_string(count + 1) + " eigenfunctions; the body has " +
                                       std::to_string(data.spectral.eigenfunctions.cols()));
    }
    t.vertex_values = data.spectral.eigenfunctions.middleCols(1, count);
    t.names = indexed("laplacian", count);
  }

  void slope(Term& t, const std::string&, const std::string&) {
    t.vertex_values = data.slope.slope_deg;
    t.names = {"slope"};
  }

  void slope_multiscale(Term& t, const std::string&, const std::string&) {
    t.vertex_values = data.slope_multiscale_deg;
    for (double r : data.scales_m) t.names.push_back("slope@" + std::to_string(r) + "m");
  }

  void roughness(Term& t, const std::string&, const std::string&) {
    t.vertex_values.resize(data.mesh.num_vertices(), 2 * data.roughness.normal_spread_deg.cols());
    t.vertex_values << data.roughness.normal_spread_deg, data.roughness.plane_residual;
    for (double r : data.scales_m) t.names.push_back("normal-spread@" + std::to_string(r) + "m");
    for (double r : data.scales_m) t.names.push_back("plane-residual@" + std::to_string(r) + "m");
  }

  void geopotential(Term& t, const std::string&, const std::string&) {
    t.vertex_values = data.slope.geopotential;
    t.names = {"geopotential"};
  }

  void pca(Term& t, const std::string& text, const std::string& arg) {
    const auto open = arg.find('(');
    if (open == std::string::npos || arg.back() != ')') throw InputError("features", "'" + text + "': expected pca:N(SPEC)");
    const int count = parse_int(arg.substr(0, open), text);
    t.kind = Term::Kind::pca;
    t.inner = std::unique_ptr<FeatureMap>(
        new FeatureMap(arg.substr(open + 1, arg.size() - open - 2), data, scene, sites, heading_axis, distances_from));
    const Eigen::MatrixXd f = t.inner->at_vertices().rightCols(t.inner->size() - 1);
    if (count > f.cols()) throw InputError("features", "'" + text + "': more components than inner features");
    // Area-weighted covariance over the surface (vertex masses), so dense patches do not dominate.
    const Eigen::VectorXd w = cotangent_laplacian(data.mesh).mass;
    const double total = w.sum();
    t.mean = (w.transpose() * f) / total;
    const Eigen::MatrixXd centred = f.rowwise() - t.mean;
    const Eigen::MatrixXd cov = centred.transpose() * w.asDiagonal() * centred / total;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
    t.components = eig.eigenvectors().rightCols(count).rowwise().reverse();  // largest variance first
    t.names = indexed("pca", count);
  }

  /// The families a spec may name (documented in feature_map.hpp): name, whether it takes an
  /// argument after ':', and its builder.
  struct Family {
    const char* name;
    bool takes_argument;
    void (Builder::*build)(Term&, const std::string& text, const std::string& arg);
  };
  static constexpr Family kFamilies[] = {
      {"xyz-monomials", true, &Builder::xyz_monomials}, {"euclid-sites", false, &Builder::euclid_sites},
      {"geodesic-sites", false, &Builder::geodesic_sites}, {"geodesic-bearing", true, &Builder::geodesic_bearing},
      {"uv-monomials", true, &Builder::uv_monomials},     {"laplacian", true, &Builder::laplacian},
      {"slope", false, &Builder::slope},                  {"slope-multiscale", false, &Builder::slope_multiscale},
      {"roughness", false, &Builder::roughness},          {"geopotential", false, &Builder::geopotential},
      {"pca", true, &Builder::pca},                      {"geodesic-kernel", true, &Builder::geodesic_kernel},
  };
};

FeatureMap::FeatureMap(const std::string& spec, const SurfaceData& data, const raycast::Scene& scene, const std::vector<Site>& sites,
                       const Eigen::Vector3d& heading_axis, const DistancesFrom& distances_from)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.spec = spec;
  s.data = &data;
  s.scene = &scene;
  s.vertices = vertex_locations(data.mesh);
  s.names.push_back("constant");
  const mesh::TriMesh& m = data.mesh;
  const Eigen::Vector3d centre = m.vertices.colwise().mean().transpose();
  Builder b{data, scene, sites, heading_axis, distances_from, sites, centre,
            (m.vertices.rowwise() - centre.transpose()).rowwise().norm().maxCoeff(), nullptr, {}};
  if (scene.mesh().num_faces() != m.num_faces() || scene.mesh().num_vertices() != m.num_vertices() ||
      mesh::mesh_digest(scene.mesh()) != mesh::mesh_digest(m)) {
    throw InputError("features", "the scene must be built from the body's own mesh");
  }
  for (Site& site : b.snapped) {
    if (!site.centre.allFinite() || !(site.radius_m > 0.0) || !std::isfinite(site.radius_m) || (site.centre - b.centre).norm() > 3.0 * b.reach) {
      throw InputError("features", "a site must be a finite point near the body with a positive radius");
    }
    site.centre = scene.closest_point(site.centre)->point;
  }
  for (const std::string& text : split_terms(spec)) {
    const auto colon = text.find(':');
    const std::string family = text.substr(0, colon);
    const std::string arg = colon == std::string::npos ? "" : text.substr(colon + 1);
    const auto* f = std::find_if(std::begin(Builder::kFamilies), std::end(Builder::kFamilies),
                                 [&](const Builder::Family& x) { return family == x.name; });
    if (f == std::end(Builder::kFamilies)) {
      throw InputError("features", "unknown feature family '" + family + "' (see hopnav --help for the list)");
    }
    if (!f->takes_argument && !arg.empty()) throw InputError("features", "'" + text + "' takes no argument");
    Term t;
    (b.*(f->build))(t, text, arg);
    if (t.kind == Term::Kind::vertex && t.vertex_values.rows() != m.num_vertices()) {
      throw InputError("features", "'" + text + "': the body file lacks this field");
    }
    // Normalization over the vertices (for per-corner values: over every corner, which bound
    // every interpolated value, seam sides included).
    const Eigen::MatrixXd raw = t.kind == Term::Kind::corner ? t.vertex_values : t.raw(s.vertices, m);
    t.lo = t.unit ? Eigen::RowVectorXd::Zero(raw.cols()) : Eigen::RowVectorXd(raw.colwise().minCoeff());
    t.span = t.unit ? Eigen::RowVectorXd::Ones(raw.cols()) : Eigen::RowVectorXd(raw.colwise().maxCoeff() - t.lo);
    for (Eigen::Index c = 0; c < t.span.size(); ++c) {
      if (!(t.span(c) > 0.0)) t.span(c) = 1.0;  // a feature constant over the body reads 0
    }
    for (const auto& name : t.names) s.names.push_back(name);
    s.terms.push_back(std::move(t));
  }
}

FeatureMap::~FeatureMap() = default;
namespace {

const Body& non_null(const std::shared_ptr<const Body>& body) {
  if (!body) throw Error("FeatureMap: no body");
  return *body;
}

}  // namespace

FeatureMap::FeatureMap(const std::string& spec, std::shared_ptr<const Body> body, const std::vector<Site>& sites)
    : FeatureMap(spec, non_null(body).data(), *non_null(body).scene(), sites, non_null(body).heading_reference(),
                 [raw = body.get()](std::int32_t source) { return raw->geodesic_distances_from(source); }) {
  impl_->owner = std::move(body);
}

FeatureMap::FeatureMap(FeatureMap&&) noexcept = default;
FeatureMap& FeatureMap::operator=(FeatureMap&&) noexcept = default;

Eigen::MatrixXd FeatureMap::evaluate(const Points3& states) const {
  if (!states.allFinite()) throw InputError("features", "a state is not a finite point");
  Locations l;
  Eigen::VectorXd signed_distance;
  impl_->scene->closest_points(states, l.points, signed_distance, l.faces);
  const mesh::TriMesh& m = impl_->data->mesh;
  l.bary.resize(states.rows(), 3);
  tbb::parallel_for(Eigen::Index{0}, states.rows(), [&](Eigen::Index i) {
    // Barycentrics of the closest point on its face (the batch query returns point and face).
    const auto f = l.faces(i);
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)).transpose(), b = m.vertices.row(m.faces(f, 1)).transpose(),
                          c = m.vertices.row(m.faces(f, 2)).transpose(), p = l.points.row(i).transpose();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double area2 = n.squaredNorm();
    const double wb = (p - a).cross(c - a).dot(n) / area2, wc = (b - a).cross(p - a).dot(n) / area2;
    l.bary.row(i) << 1.0 - wb - wc, wb, wc;
  });
  return impl_->evaluate(l);
}

Eigen::MatrixXd FeatureMap::at_vertices() const { return impl_->evaluate(impl_->vertices); }
Eigen::Index FeatureMap::size() const { return static_cast<Eigen::Index>(impl_->names.size()); }
const std::vector<std::string>& FeatureMap::names() const { return impl_->names; }
const std::string& FeatureMap::spec() const { return impl_->spec; }

Eigen::VectorXi FeatureMap::scale_groups() const {
  Eigen::VectorXi out(size());
  out(0) = -1;  // the constant feature
  Eigen::Index c = 1;
  int group = 0;
  for (const Term& t : impl_->terms) {
    out.segment(c, t.cols()).setConstant(t.unit ? group++ : -1);
    c += t.cols();
  }
  return out;
}

}  // namespace hopnav::surface_features
