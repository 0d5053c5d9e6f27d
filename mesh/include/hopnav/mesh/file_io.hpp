#pragma once
/// Moved to hopnav/core/file_io.hpp (the core module); this forwarding header is kept for one release.
#include "hopnav/core/file_io.hpp"

namespace hopnav::mesh {
using core::read_file;
using core::require_regular_file;
using core::write_file_atomically;
using core::AtomicFile;
using core::read_points_csv;
using core::write_csv;
using core::lower_extension;
}  // namespace hopnav::mesh
