#include "hopnav/viz/colormap.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace hopnav::viz {

std::optional<Colormap> parse_colormap(const std::string& name) {
  if (name == "viridis") return Colormap::viridis;
  if (name == "turbo") return Colormap::turbo;
  return std::nullopt;
}

const char* to_string(Colormap map) { return map == Colormap::viridis ? "viridis" : "turbo"; }

Rgb colour_at(Colormap map, double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  // No colour-map library is among the dependencies; both maps are published as polynomial fits
  // (viridis: Matt Zucker's degree-6 least-squares fit of matplotlib's table; turbo: Anton
  // Mikhailov's degree-5 fit from Google's announcement): viridis within 0.02 per component, turbo
  // within about 0.1 near its ends (tests/viz/test_render.cpp checks both against the tables).
  Eigen::Vector3d c;
  if (map == Colormap::viridis) {
    static const double k[7][3] = {{0.2777273272234177, 0.005407344544966578, 0.3340998053353061},
                                   {0.1050930431085774, 1.404613529898575, 1.384590162594685},
                                   {-0.3308618287255563, 0.214847559468213, 0.09509516302823659},
                                   {-4.634230498983486, -5.799100973351585, -19.33244095627987},
                                   {6.228269936347081, 14.17993336680509, 56.69055260068105},
                                   {4.776384997670288, -13.74514537774601, -65.35303263337234},
                                   {-5.435455855934631, 4.645852612178535, 26.3124352495832}};
    for (int i = 0; i < 3; ++i) {
      double v = 0.0;
      for (int p = 6; p >= 0; --p) v = v * t + k[p][i];
      c(i) = v;
    }
  } else {
    static const double k[6][3] = {{0.13572138, 0.09140261, 0.10667330},     {4.61539260, 2.19418839, 12.64194608},
                                   {-42.66032258, 4.84296658, -60.58204836}, {132.13108234, -14.18503333, 110.36276771},
                                   {-152.94239396, 4.27729857, -89.90310912}, {59.28637943, 2.82956604, 27.34824973}};
    for (int i = 0; i < 3; ++i) {
      double v = 0.0;
      for (int p = 5; p >= 0; --p) v = v * t + k[p][i];
      c(i) = v;
    }
  }
  return c.cwiseMax(0.0).cwiseMin(1.0).cast<float>();
}

namespace {
std::string tick(double x) { return fmt::format("{:.4g}", x); }
}  // namespace

void draw_colour_bar(Image& image, int x, int y, int w, int h, Colormap map, const ColourRange& range, const std::string& label,
                     int text_scale) {
  const int scale = text_scale > 0 ? text_scale : std::max(1, h / 160);
  for (int j = 0; j < h; ++j) {
    const Rgb c = colour_at(map, 1.0 - (j + 0.5) / h);
    fill_rect(image, x, y + j, w, 1, c);
  }
  const Rgb ink(0.1f, 0.1f, 0.1f);
  draw_rect(image, x - 1, y - 1, w + 2, h + 2, ink);
  const double values[3] = {range.hi, 0.5 * (range.lo + range.hi), range.lo};
  for (int k = 0; k < 3; ++k) {
    const int ty = y + k * (h - 1) / 2;
    fill_rect(image, x + w, ty, 4 * scale, 1, ink);
    const std::string text = tick(values[k]);
    draw_text(image, x + w + 6 * scale, ty - text_size(text, scale).y() / 2, text, ink, scale);
  }
  const Eigen::Vector2i size = text_size(label, scale);
  draw_text(image, x + w / 2 - size.x() / 2, y - size.y() - 6 * scale, label, ink, scale);
}

}  // namespace hopnav::viz
