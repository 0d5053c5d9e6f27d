#include "hopnav/core/limits.hpp"

#include <atomic>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "hopnav/core/error.hpp"

namespace hopnav::core {

namespace {

std::atomic<std::uint64_t>& explicit_limit() {
  static std::atomic<std::uint64_t> limit{0};
  return limit;
}

}  // namespace

std::uint64_t parse_byte_size(const std::string& text, const std::string& source) {
  std::uint64_t value = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || ptr == first) throw InputError(source, "expected a byte size such as 512M or 8G, got '" + text + "'");
  std::string suffix(ptr, last);
  for (char& c : suffix) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  int shift = -1;
  if (suffix.empty() || suffix == "B") shift = 0;
  for (const auto& [letter, s] : {std::pair{'K', 10}, {'M', 20}, {'G', 30}, {'T', 40}}) {
    const std::string l(1, letter);
    if (suffix == l || suffix == l + "B" || suffix == l + "IB") shift = s;
  }
  if (shift < 0) throw InputError(source, "unknown size suffix in '" + text + "' (use K, M, G or T)");
  if (value == 0 || value > (std::uint64_t{1} << (62 - shift))) throw InputError(source, "size '" + text + "' must lie between 1 byte and 4 EiB");
  return value << shift;
}

std::uint64_t input_memory_limit() {
  if (const std::uint64_t set = explicit_limit().load(); set != 0) return set;
  if (const char* env = std::getenv("HOPNAV_MAX_INPUT_MEMORY"); env != nullptr && *env != '\0') {
    return parse_byte_size(env, "HOPNAV_MAX_INPUT_MEMORY");
  }
  return kDefaultInputMemoryLimit;
}

void set_input_memory_limit(std::uint64_t bytes) { explicit_limit().store(bytes); }

std::string format_bytes(std::uint64_t bytes) {
  if (bytes < 1024) return std::to_string(bytes) + (bytes == 1 ? " byte" : " bytes");
  const char* units[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = static_cast<double>(bytes);
  int u = -1;
  while (v >= 1024.0 && u < 5) {
    v /= 1024.0;
    ++u;
  }
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, v < 10.0 ? "%.1f %s" : "%.0f %s", v, units[u]);
  return buffer;
}

void check_input_allocation(const std::string& file, std::uint64_t bytes, const std::string& what) {
  const std::uint64_t limit = input_memory_limit();
  if (bytes <= limit) return;
  throw InputError(file, what + " would need " + (bytes == UINT64_MAX ? std::string("more than 16 EiB") : format_bytes(bytes)) +
                             ", above the input memory limit of " + format_bytes(limit) +
                             " (raise it with --max-input-memory or HOPNAV_MAX_INPUT_MEMORY if the file is genuine)");
}

double reader_timeout_s(std::uint64_t file_bytes) {
  double base = 20.0;
  if (const char* env = std::getenv("HOPNAV_READER_TIMEOUT_S"); env != nullptr && *env != '\0') {
    char* end = nullptr;
    base = std::strtod(env, &end);
    if (end == env || *end != '\0' || !std::isfinite(base) || base <= 0.0) {
      throw InputError("HOPNAV_READER_TIMEOUT_S", std::string("expected a positive number of seconds, got '") + env + "'");
    }
  }
  return base * (1.0 + static_cast<double>(file_bytes) / 1e8);
}

}  // namespace hopnav::core
