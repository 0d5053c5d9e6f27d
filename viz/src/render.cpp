#include "hopnav/viz/render.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "hopnav/core/error.hpp"

namespace hopnav::viz {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// The camera's orthonormal basis: forward, right, up.
struct Basis {
  Eigen::Vector3d f, r, u;
  double tan_half = 0.0, aspect = 1.0;
};

Basis basis(const Camera& camera, int width, int height) {
  Basis b;
  b.f = (camera.target - camera.eye).normalized();
  Eigen::Vector3d up = camera.up.normalized();
  if (std::abs(b.f.dot(up)) > 0.999) up = std::abs(b.f.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitY();
  b.r = b.f.cross(up).normalized();
  b.u = b.r.cross(b.f);
  b.tan_half = std::tan(0.5 * camera.vertical_fov_deg * kDeg);
  b.aspect = static_cast<double>(width) / height;
  return b;
}

}  // namespace

Camera orbit_camera(const Eigen::Vector3d& centre, double radius_m, double azimuth_deg, double elevation_deg, double distance_factor,
                    double vertical_fov_deg) {
  if (!(radius_m > 0.0) || !(distance_factor > 0.0) || !(vertical_fov_deg > 0.0 && vertical_fov_deg < 180.0)) {
    throw InputError("camera", "radius, distance factor and field of view must be positive (fov below 180 deg)");
  }
  const double az = azimuth_deg * kDeg, el = elevation_deg * kDeg;
  const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  Camera c;
  const double fill_distance = radius_m / std::sin(0.5 * vertical_fov_deg * kDeg);
  c.eye = centre + distance_factor * fill_distance * dir;
  c.target = centre;
  c.up = std::abs(dir.z()) > 0.999 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
  c.vertical_fov_deg = vertical_fov_deg;
  return c;
}

bool named_view(const std::string& name, double& azimuth_deg, double& elevation_deg) {
  struct View {
    const char* name;
    double az, el;
  };
  static const View views[] = {{"+x", 0, 0},    {"-x", 180, 0}, {"+y", 90, 0}, {"-y", 270, 0},
                               {"+z", 0, 90},   {"-z", 0, -90}, {"iso", 45, 35.264}};
  for (const View& v : views) {
    if (name == v.name) {
      azimuth_deg = v.az;
      elevation_deg = v.el;
      return true;
    }
  }
  return false;
}

Frame render(const raycast::Scene& scene, const Camera& camera, const Eigen::MatrixX3f& vertex_colour, const std::vector<SurfaceRing>& rings,
             const RenderOptions& options) {
  const mesh::TriMesh& m = scene.mesh();
  if (options.width <= 0 || options.height <= 0 || options.width > 16384 || options.height > 16384) {
    throw InputError("render", "image size must be 1-16384 px per side");
  }
  if (vertex_colour.rows() != 0 && vertex_colour.rows() != m.num_vertices()) {
    throw InputError("render", "one colour per vertex needed (" + std::to_string(m.num_vertices()) + "), got " +
                                   std::to_string(vertex_colour.rows()));
  }
  const Basis b = basis(camera, options.width, options.height);
  const Points3 normals = mesh::area_weighted_vertex_normals(m);
  const Eigen::Vector3d lo = m.vertices.colwise().minCoeff(), hi = m.vertices.colwise().maxCoeff();
  const double far = (camera.eye - 0.5 * (lo + hi)).norm() + 2.0 * (hi - lo).norm();
  const Eigen::Vector3d light = options.light_direction.squaredNorm() > 0.0 ? Eigen::Vector3d(options.light_direction.normalized())
                                                                            : Eigen::Vector3d(-b.f);
  const bool headlight = options.light_direction.squaredNorm() == 0.0;
  Frame frame;
  frame.image = Image(options.width, options.height, options.background);
  frame.depth.assign(static_cast<std::size_t>(options.width) * options.height, std::numeric_limits<float>::infinity());
  frame.face.assign(frame.depth.size(), -1);
  frame.camera = camera;
  const Rgb grey(0.78f, 0.78f, 0.76f);
  tbb::parallel_for(0, options.height, [&](int y) {
    for (int x = 0; x < options.width; ++x) {
      const double sx = (2.0 * (x + 0.5) / options.width - 1.0) * b.tan_half * b.aspect;
      const double sy = (1.0 - 2.0 * (y + 0.5) / options.height) * b.tan_half;
      const Eigen::Vector3d dir = (b.f + sx * b.r + sy * b.u).normalized();
      const auto hit = scene.first_hit(camera.eye, camera.eye + far * dir);
      if (!hit) continue;
      const auto f = hit->face;
      const double w1 = hit->u, w2 = hit->v, w0 = 1.0 - w1 - w2;
      const int i0 = m.faces(f, 0), i1 = m.faces(f, 1), i2 = m.faces(f, 2);
      Eigen::Vector3d n = w0 * normals.row(i0) + w1 * normals.row(i1) + w2 * normals.row(i2);
      n = n.squaredNorm() > 0.0 ? n.normalized() : hit->normal;
      Rgb base = grey;
      if (vertex_colour.rows() > 0) {
        base = static_cast<float>(w0) * vertex_colour.row(i0) + static_cast<float>(w1) * vertex_colour.row(i1) +
               static_cast<float>(w2) * vertex_colour.row(i2);
      }
      double diffuse = std::max(0.0, n.dot(light));
      if (options.shadows && !headlight && diffuse > 0.0) {
        const Eigen::Vector3d from = hit->point + 1e-5 * (hi - lo).norm() * hit->normal;  // off the surface, in body units
        if (scene.any_hit(from, from + far * light)) diffuse = 0.0;
      }
      const float shade = static_cast<float>(options.ambient + (1.0 - options.ambient) * diffuse);
      Rgb c = base * shade;
      for (const SurfaceRing& ring : rings) {
        const double d = (hit->point - ring.centre).norm();
        if (std::abs(d - ring.radius_m) <= 0.5 * ring.width_m) {
          c = ring.colour * (0.55f + 0.45f * shade);
        } else if (d < ring.radius_m && ring.fill > 0.0f) {
          c = (1.0f - ring.fill) * c + ring.fill * ring.colour * shade;
        }
      }
      const std::size_t k = static_cast<std::size_t>(y) * options.width + x;
      frame.image.set(x, y, c);
      frame.depth[k] = static_cast<float>(hit->t * far);
      frame.face[k] = f;
    }
  });
  return frame;
}

Eigen::Vector3d project(const Frame& frame, const Eigen::Vector3d& p) {
  const Basis b = basis(frame.camera, frame.image.width, frame.image.height);
  const Eigen::Vector3d d = p - frame.camera.eye;
  const double z = d.dot(b.f);
  if (z <= 0.0) return {0.0, 0.0, z};
  const double sx = d.dot(b.r) / z / (b.tan_half * b.aspect), sy = d.dot(b.u) / z / b.tan_half;
  return {0.5 * (sx + 1.0) * frame.image.width, 0.5 * (1.0 - sy) * frame.image.height, d.norm()};
}

void draw_polyline(Frame& frame, const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& points, const Rgb& colour,
                   double width_px, double depth_slack_m, float hidden_alpha) {
  Image& image = frame.image;
  const double r = 0.5 * std::max(width_px, 1.0);
  for (Eigen::Index k = 1; k < points.rows(); ++k) {
    const Eigen::Vector3d a = points.row(k - 1), c = points.row(k);
    const Eigen::Vector3d pa = project(frame, a), pc = project(frame, c);
    if (pa.z() <= 0.0 || pc.z() <= 0.0) continue;
    const double pixels = (pc.head<2>() - pa.head<2>()).norm();
    const int steps = std::clamp(static_cast<int>(std::ceil(2.0 * pixels)), 1, 100000);
    for (int s = 0; s <= steps; ++s) {
      const Eigen::Vector3d q = project(frame, a + (c - a) * (static_cast<double>(s) / steps));
      for (int y = static_cast<int>(std::floor(q.y() - r)); y <= static_cast<int>(std::ceil(q.y() + r)); ++y) {
        for (int x = static_cast<int>(std::floor(q.x() - r)); x <= static_cast<int>(std::ceil(q.x() + r)); ++x) {
          const double dx = x + 0.5 - q.x(), dy = y + 0.5 - q.y();
          if (!image.contains(x, y) || dx * dx + dy * dy > r * r) continue;
          const float surface = frame.depth[static_cast<std::size_t>(y) * image.width + x];
          if (q.z() <= surface + depth_slack_m) {
            image.set(x, y, colour);
          } else if (hidden_alpha > 0.0f) {
            image.set(x, y, (1.0f - hidden_alpha) * image.get(x, y) + hidden_alpha * colour);
          }
        }
      }
    }
  }
}

}  // namespace hopnav::viz
