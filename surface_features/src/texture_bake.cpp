#include "hopnav/surface_features/texture_bake.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hopnav/core/error.hpp"

namespace hopnav::surface_features {

Texels bake_field(const mesh::TriMesh& mesh, const Eigen::MatrixX2d& corner_uv, const Eigen::VectorXd& vertex_field, int width,
                  int height, int padding_px) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) throw InputError("texture", "size must be 1-16384 px per side");
  if (corner_uv.rows() != 3 * mesh.num_faces()) throw InputError("texture", "the body has no uv atlas for its faces");
  if (vertex_field.size() != mesh.num_vertices()) throw InputError("texture", "one field value per vertex needed");
  if (!corner_uv.allFinite() || corner_uv.minCoeff() < -1.0 || corner_uv.maxCoeff() > 2.0) {
    throw InputError("texture", "uv coordinates outside [-1, 2] or not finite");
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Texels t = Texels::Constant(height, width, nan);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    // Texel-space corners (x right, y down).
    Eigen::Vector2d p[3];
    double value[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = {corner_uv(3 * f + k, 0) * width, (1.0 - corner_uv(3 * f + k, 1)) * height};
      value[k] = vertex_field(mesh.faces(f, k));
    }
    const double area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
    if (!(std::abs(area) > 0.0)) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x(), p[1].x(), p[2].x()}))));
    const int x1 = std::min(width - 1, static_cast<int>(std::ceil(std::max({p[0].x(), p[1].x(), p[2].x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y(), p[1].y(), p[2].y()}))));
    const int y1 = std::min(height - 1, static_cast<int>(std::ceil(std::max({p[0].y(), p[1].y(), p[2].y()}))));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d c(x + 0.5, y + 0.5);
        double w[3];
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector2d a = p[(k + 1) % 3] - c, b = p[(k + 2) % 3] - c;
          w[k] = (a.x() * b.y() - a.y() * b.x()) / area;
        }
        // A small tolerance so that texels on shared edges are covered by one face or the other.
        if (w[0] < -1e-9 || w[1] < -1e-9 || w[2] < -1e-9) continue;
        t(y, x) = static_cast<float>(w[0] * value[0] + w[1] * value[1] + w[2] * value[2]);
      }
    }
  }
  for (int pass = 0; pass < padding_px; ++pass) {
    Texels next = t;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        if (!std::isnan(t(y, x))) continue;
        float sum = 0.0f;
        int n = 0;
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= width || ny[k] >= height || std::isnan(t(ny[k], nx[k]))) continue;
          sum += t(ny[k], nx[k]);
          ++n;
        }
        if (n > 0) next(y, x) = sum / static_cast<float>(n);
      }
    }
    t = std::move(next);
  }
  return t;
}

viz::Image colour_texels(const Texels& texels, viz::Colormap map, const viz::ColourRange& range, const viz::Rgb& empty) {
  viz::Image image(static_cast<int>(texels.cols()), static_cast<int>(texels.rows()), empty);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (!std::isnan(texels(y, x))) image.set(x, y, viz::colour_at(map, range.place(texels(y, x))));
    }
  }
  return image;
}

}  // namespace hopnav::surface_features
