#pragma once
/// Moved to hopnav/core/limits.hpp (the core module); this forwarding header is kept for one release.
#include "hopnav/core/limits.hpp"

namespace hopnav::mesh {
using core::kDefaultInputMemoryLimit;
using core::input_memory_limit;
using core::set_input_memory_limit;
using core::parse_byte_size;
using core::format_bytes;
using core::check_input_allocation;
using core::saturating_mul;
using core::reader_timeout_s;
}  // namespace hopnav::mesh
