#pragma once
/// Moved to hopnav/viz/render.hpp (the viz module); this forwarding header (installed with viz, which it needs) is kept for one release.
#include "hopnav/viz/render.hpp"

namespace hopnav::raycast {
using viz::Camera;
using viz::orbit_camera;
using viz::named_view;
using viz::RenderOptions;
using viz::SurfaceRing;
using viz::Frame;
using viz::render;
using viz::project;
using viz::draw_polyline;
}  // namespace hopnav::raycast
