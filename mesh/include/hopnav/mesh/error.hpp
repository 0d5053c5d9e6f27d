#pragma once
/// Moved to hopnav/core/error.hpp (the core module); this forwarding header is kept for one release.
#include "hopnav/core/error.hpp"
