#pragma once
/// Perceptually uniform colour maps and the colour bar that labels them.
#include <optional>
#include <string>

#include "hopnav/viz/image.hpp"

namespace hopnav::viz {

enum class Colormap {
  viridis,  ///< matplotlib's default: perceptually uniform, colour-blind safe, monotone lightness
  turbo,    ///< Google's rainbow-like map with smooth lightness (more contrast, not monotone)
};

std::optional<Colormap> parse_colormap(const std::string& name);
const char* to_string(Colormap map);

/// The colour at t ∈ [0, 1] (clamped; NaN → 0): sRGB components in [0, 1]. Polynomial fits to the
/// published tables: viridis within 0.02 per component, turbo within about 0.1 (at its ends).
Rgb colour_at(Colormap map, double t);

/// A value range for a colour map; values are placed at (x − lo) / (hi − lo).
struct ColourRange {
  double lo = 0.0, hi = 1.0;
  [[nodiscard]] double place(double x) const { return hi > lo ? (x - lo) / (hi - lo) : 0.5; }
};

/// A vertical colour bar in the box (x, y, w, h) [px], `hi` at the top, with tick labels at both
/// ends and the middle, and `label` (units included) above it; text at `text_scale` (0: from h).
void draw_colour_bar(Image& image, int x, int y, int w, int h, Colormap map, const ColourRange& range,
                     const std::string& label, int text_scale = 0);

}  // namespace hopnav::viz
