#pragma once
/// Moved to hopnav/viz/image.hpp (the viz module); this forwarding header (installed with viz, which it needs) is kept for one release.
#include "hopnav/viz/image.hpp"

namespace hopnav::raycast {
using viz::Rgb;
using viz::Image;
using viz::to_byte;
using viz::encode_png;
using viz::write_png;
using viz::read_png;
using viz::fill_rect;
using viz::draw_rect;
using viz::fill_disc;
using viz::paste;
using viz::text_size;
using viz::draw_text;
}  // namespace hopnav::raycast
