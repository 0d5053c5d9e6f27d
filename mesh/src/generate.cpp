#include "hopnav/mesh/generate.hpp"

#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <vector>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/core/random.hpp"

namespace hopnav::mesh {

BodyKind parse_body_kind(const std::string& text) {
  if (text == "sphere") return BodyKind::sphere;
  if (text == "ellipsoid") return BodyKind::ellipsoid;
  if (text == "contact-binary") return BodyKind::contact_binary;
  throw InputError("--kind", "expected sphere, ellipsoid or contact-binary, got '" + text + "'");
}

TriMesh geodesic_sphere(int n) {
  if (n < 1) throw InputError("--faces", "geodesic frequency must be at least 1");
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  const std::array<Eigen::Vector3d, 12> corners = {
      Eigen::Vector3d(-1, phi, 0), Eigen::Vector3d(1, phi, 0),  Eigen::Vector3d(-1, -phi, 0),
      Eigen::Vector3d(1, -phi, 0), Eigen::Vector3d(0, -1, phi), Eigen::Vector3d(0, 1, phi),
      Eigen::Vector3d(0, -1, -phi), Eigen::Vector3d(0, 1, -phi), Eigen::Vector3d(phi, 0, -1),
      Eigen::Vector3d(phi, 0, 1),  Eigen::Vector3d(-phi, 0, -1), Eigen::Vector3d(-phi, 0, 1)};
  std::array<std::array<int, 3>, 20> faces = {{{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                               {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                               {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                               {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}}};
  for (auto& f : faces) {  // make every base face wind outward
    const Eigen::Vector3d& a = corners[static_cast<std::size_t>(f[0])];
    const Eigen::Vector3d& b = corners[static_cast<std::size_t>(f[1])];
    const Eigen::Vector3d& c = corners[static_cast<std::size_t>(f[2])];
    if ((b - a).cross(c - a).dot(a + b + c) < 0.0) std::swap(f[1], f[2]);
  }
  std::vector<Eigen::Vector3d> points;
  for (const auto& c : corners) points.push_back(c.normalized());
  // Points on each edge are made once, from the lower-numbered corner, so faces share them.
  std::map<std::pair<int, int>, int> edge_first;
  for (const auto& f : faces) {
    for (int e = 0; e < 3; ++e) {
      const int a = std::min(f[static_cast<std::size_t>(e)], f[static_cast<std::size_t>((e + 1) % 3)]);
      const int b = std::max(f[static_cast<std::size_t>(e)], f[static_cast<std::size_t>((e + 1) % 3)]);
      if (edge_first.count({a, b})) continue;
      edge_first[{a, b}] = static_cast<int>(points.size());
      for (int k = 1; k < n; ++k) {
        const double t = static_cast<double>(k) / n;
        points.push_back(((1 - t) * corners[static_cast<std::size_t>(a)] + t * corners[static_cast<std::size_t>(b)]).normalized());
      }
    }
  }
  auto edge_point = [&](int p, int q, int k) {  // k steps from p toward q, 0 < k < n
    if (p < q) return edge_first.at({p, q}) + k - 1;
    return edge_first.at({q, p}) + (n - k) - 1;
  };
  std::vector<std::array<int, 3>> tris;
  for (const auto& f : faces) {
    const int A = f[0], B = f[1], C = f[2];
    std::map<std::pair<int, int>, int> interior;
    auto index = [&](int i, int j) -> int {
      if (i == 0 && j == 0) return A;
      if (i == n) return B;
      if (j == n) return C;
      if (j == 0) return edge_point(A, B, i);
      if (i == 0) return edge_point(A, C, j);
      if (i + j == n) return edge_point(B, C, j);
      auto it = interior.find({i, j});
      if (it != interior.end()) return it->second;
      const double u = static_cast<double>(i) / n, v = static_cast<double>(j) / n;
      const Eigen::Vector3d p = (1 - u - v) * corners[static_cast<std::size_t>(A)] +
                                u * corners[static_cast<std::size_t>(B)] + v * corners[static_cast<std::size_t>(C)];
      points.push_back(p.normalized());
      return interior[{i, j}] = static_cast<int>(points.size()) - 1;
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n - i; ++j) {
        tris.push_back({index(i, j), index(i + 1, j), index(i, j + 1)});
        if (i + j <= n - 2) tris.push_back({index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)});
      }
    }
  }
  TriMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) mesh.vertices.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  mesh.faces.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t f = 0; f < tris.size(); ++f) {
    mesh.faces.row(static_cast<Eigen::Index>(f)) << tris[f][0], tris[f][1], tris[f][2];
  }
  return mesh;
}

namespace {

int frequency_for(std::int64_t target_faces) {
  if (target_faces < 20 || target_faces > 200'000'000) {
    throw InputError("--faces", "face count must be between 20 and 2e8, got " + std::to_string(target_faces));
  }
  return std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(target_faces) / 20.0))));
}

struct Lobe {
  Eigen::Vector3d centre;
  Eigen::Vector3d axes;
  /// Approximate signed distance [m], negative inside.
  [[nodiscard]] double field(const Eigen::Vector3d& x) const {
    return ((x - centre).cwiseQuotient(axes).norm() - 1.0) * axes.minCoeff();
  }
};

double smooth_min(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k / 4.0;
}

/// Compactly supported bump in direction `dir` on the unit sphere of directions.
struct Bump {
  Eigen::Vector3d dir;
  double angular_radius;
  double height;
  [[nodiscard]] double at(const Eigen::Vector3d& d) const {
    const double w = 1.0 - 2.0 * (1.0 - d.dot(dir)) / (angular_radius * angular_radius);
    return w > 0.0 ? height * w * w : 0.0;
  }
};

Eigen::Vector3d random_direction(core::Rng& rng) {
  const double z = rng.uniform(-1.0, 1.0);
  const double a = rng.uniform(0.0, 2.0 * std::numbers::pi);
  const double s = std::sqrt(1.0 - z * z);
  return {s * std::cos(a), s * std::sin(a), z};
}

/// An Itokawa-like contact binary: two ellipsoidal lobes blended at a neck, with seeded
/// large-scale relief, boulders and small-scale roughness, as a radial height field around a
/// point inside both lobes (so the surface is always a closed, embedded sphere).
TriMesh contact_binary(const GenerateOptions& o) {
  TriMesh mesh = geodesic_sphere(frequency_for(o.target_faces));
  // Lobe sizes after Itokawa's "body" and "head" (Demura et al. 2006), before the final scaling.
  const Lobe body{{-85.0, 0.0, 0.0}, {195.0, 145.0, 105.0}};
  const Lobe head{{170.0, 8.0, 12.0}, {118.0, 100.0, 90.0}};
  const Eigen::Vector3d star_centre(90.0, 0.0, 0.0);  // inside both lobes
  auto field = [&](const Eigen::Vector3d& x) { return smooth_min(body.field(x), head.field(x), 25.0); };

  core::Rng rng(o.seed, core::stream_tag::kBodyShape);
  std::vector<Bump> bumps;
  for (int k = 0; k < 24; ++k) {  // large relief: ±8 m over 60-120 m
    const double size = rng.uniform(60.0, 120.0);
    bumps.push_back({random_direction(rng), size / 200.0, rng.uniform(-8.0, 8.0)});
  }
  for (int k = 0; k < o.boulders; ++k) {  // boulders: 4-15 m across, standing half their radius
    const double size = rng.uniform(4.0, 15.0);
    bumps.push_back({random_direction(rng), size / 200.0, size * rng.uniform(0.3, 0.6)});
  }
  for (int k = 0; k < 400 && o.roughness_m > 0.0; ++k) {  // roughness at 8-20 m scale
    const double size = rng.uniform(8.0, 20.0);
    bumps.push_back({random_direction(rng), size / 200.0, o.roughness_m * rng.normal()});
  }

  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    const Eigen::Vector3d d = mesh.vertices.row(i).transpose();
    // Outermost crossing along the ray: march in from outside, then bisect.
    const double step = 2.0;
    double hi = 400.0;
    double lo = hi - step;
    while (lo > 0.0 && field(star_centre + lo * d) > 0.0) {
      hi = lo;
      lo -= step;
    }
    lo = std::max(lo, 0.0);
    for (int it = 0; it < 50; ++it) {
      const double mid = 0.5 * (lo + hi);
      (field(star_centre + mid * d) > 0.0 ? hi : lo) = mid;
    }
    double r = 0.5 * (lo + hi);
    double relief = 0.0;
    for (const Bump& b : bumps) relief += b.at(d);
    r = std::max(r + relief, 0.2 * r);
    mesh.vertices.row(i) = (star_centre + r * d).transpose();
  }
  const Box3 box = bounding_box(mesh.vertices);
  const Eigen::Vector3d scale = o.extent_m.cwiseQuotient(box.extent());
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    mesh.vertices.row(i) = (mesh.vertices.row(i) - box.min.transpose()).cwiseProduct(scale.transpose());
  }
  const Eigen::Vector3d centroid = mass_properties(mesh, 1.0).centroid_m;
  mesh.vertices.rowwise() -= centroid.transpose();
  return mesh;
}

}  // namespace

TriMesh generate_body(const GenerateOptions& o) {
  switch (o.kind) {
    case BodyKind::sphere: {
      if (!(o.radius_m > 0.0)) throw InputError("--radius", "must be positive");
      TriMesh mesh = geodesic_sphere(frequency_for(o.target_faces));
      mesh.vertices *= o.radius_m;
      return mesh;
    }
    case BodyKind::ellipsoid: {
      if (!(o.semi_axes_m.minCoeff() > 0.0)) throw InputError("--axes", "semi-axes must be positive");
      TriMesh mesh = geodesic_sphere(frequency_for(o.target_faces));
      for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
        mesh.vertices.row(i) = mesh.vertices.row(i).cwiseProduct(o.semi_axes_m.transpose());
      }
      return mesh;
    }
    case BodyKind::contact_binary:
      if (!(o.extent_m.minCoeff() > 0.0)) throw InputError("--extent", "extents must be positive");
      if (o.boulders < 0) throw InputError("--boulders", "must be non-negative");
      return contact_binary(o);
  }
  throw InternalError("unknown body kind");
}

}  // namespace hopnav::mesh
