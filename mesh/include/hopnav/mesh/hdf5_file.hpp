#pragma once
/// Moved to hopnav/core/hdf5_file.hpp (the core module); this forwarding header is kept for one release.
#include "hopnav/core/hdf5_file.hpp"

namespace hopnav::mesh {
using core::H5File;
}  // namespace hopnav::mesh
