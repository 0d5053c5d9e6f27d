#pragma once
/// Moved to hopnav/core/random.hpp (the core module); this forwarding header is kept for one release.
#include "hopnav/core/random.hpp"

namespace hopnav::mesh {
using core::mix64;
using core::Rng;
}  // namespace hopnav::mesh
