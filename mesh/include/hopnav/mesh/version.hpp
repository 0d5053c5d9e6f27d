#pragma once
/// Moved to hopnav/core/version.hpp (the core module); this forwarding header is kept for one release.
#include "hopnav/core/version.hpp"
