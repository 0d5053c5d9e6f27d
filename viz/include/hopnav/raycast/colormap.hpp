#pragma once
/// Moved to hopnav/viz/colormap.hpp (the viz module); this forwarding header (installed with viz, which it needs) is kept for one release.
#include "hopnav/viz/colormap.hpp"

namespace hopnav::raycast {
using viz::Colormap;
using viz::parse_colormap;
using viz::to_string;
using viz::colour_at;
using viz::ColourRange;
using viz::draw_colour_bar;
}  // namespace hopnav::raycast
