#pragma once
/// Limits on what one input file may make hopnav allocate or spend, so that a malformed or hostile
/// file (a header that claims 10^12 vertices, a dataset whose declared size exceeds the file) is
/// refused with a one-line error instead of exhausting the machine.
#include <cstdint>
#include <string>

namespace hopnav::core {

/// The input memory limit when neither set_input_memory_limit nor HOPNAV_MAX_INPUT_MEMORY sets
/// one: 8 GiB (a third of the 24 GiB machines hopnav is developed on; the largest shared shape,
/// 786k facets, needs ~1 GB as a body file).
inline constexpr std::uint64_t kDefaultInputMemoryLimit = std::uint64_t{8} << 30;

/// Bytes that reading one input file may allocate. Chosen, first match wins, by
/// set_input_memory_limit(), the environment variable HOPNAV_MAX_INPUT_MEMORY (a byte size as
/// parse_byte_size reads it), or kDefaultInputMemoryLimit. Throws InputError (source
/// "HOPNAV_MAX_INPUT_MEMORY") when the variable is malformed.
std::uint64_t input_memory_limit();

/// Sets the input memory limit for the whole process (the CLI's --max-input-memory). 0 restores
/// the environment/default choice.
void set_input_memory_limit(std::uint64_t bytes);

/// Parses a byte size: a whole number with an optional binary suffix K, M, G or T (also KB, KiB,
/// ...; any case), e.g. "1073741824", "512M", "8G". Throws InputError naming `source` otherwise,
/// or for 0 or a value above 2^62.
std::uint64_t parse_byte_size(const std::string& text, const std::string& source);

/// "1.5 GiB", "512 MiB", "37 bytes".
std::string format_bytes(std::uint64_t bytes);

/// Throws InputError naming `file`, saying that holding `what` would need `bytes` (saturating
/// arithmetic is the caller's job: pass UINT64_MAX for an overflow), when that exceeds the input
/// memory limit.
void check_input_allocation(const std::string& file, std::uint64_t bytes, const std::string& what);

/// a × b, saturated at UINT64_MAX (for sizes computed from counts a file declares).
[[nodiscard]] constexpr std::uint64_t saturating_mul(std::uint64_t a, std::uint64_t b) {
  return (a != 0 && b > UINT64_MAX / a) ? UINT64_MAX : a * b;
}

/// Seconds an isolated reader (see docs/robustness.md) may run on a file of `file_bytes` before it
/// is stopped and the file refused: HOPNAV_READER_TIMEOUT_S (base seconds, default 20) plus as
/// much again per 100 MB. Throws InputError when the variable is malformed.
double reader_timeout_s(std::uint64_t file_bytes);

}  // namespace hopnav::core
