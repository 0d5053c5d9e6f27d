#pragma once
// What every hopnav fuzz target shares: where inputs are written when a reader wants a file, the
// limits the harnesses run under, and the contract every reader must keep — return, or throw an
// InputError that names the file; anything else (another exception, a crash, a hang, a sanitizer
// report) is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "hopnav/core/error.hpp"
#include "hopnav/core/limits.hpp"

namespace hopnav::fuzz {

/// A scratch path for this process ("<tmp>/hopnav-fuzz-<pid>-<name>"): tmpfs when there is one.
inline std::filesystem::path scratch(const std::string& name) {
  std::error_code ec;
  const std::filesystem::path base = std::filesystem::is_directory("/dev/shm", ec) ? std::filesystem::path("/dev/shm")
                                                                                    : std::filesystem::temp_directory_path();
  return base / ("hopnav-fuzz-" + std::to_string(::getpid()) + "-" + name);
}

/// Writes the fuzzer's bytes to `path`.
inline void write_bytes(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

/// The harnesses' limits: 1 GiB of input memory (the bound, under libFuzzer's 2 GiB RSS
/// limit), and isolated readers stopped after 5 s (under libFuzzer's -timeout=10).
inline void set_limits() {
  hopnav::core::set_input_memory_limit(std::uint64_t{1} << 30);
  ::setenv("HOPNAV_READER_TIMEOUT_S", "5", 1);
}

/// Runs `read`; an InputError must name `file` (its source is the file, or the file's name without
/// or with a suffix, as for a TetGen pair). Anything else escapes and libFuzzer reports it.
template <class F>
void expect_clean(const std::string& file, F&& read) {
  try {
    read();
  } catch (const hopnav::InputError& e) {
    const std::string& source = e.source();
    if (source.rfind(file, 0) != 0 && file.rfind(source, 0) != 0) {
      std::fprintf(stderr, "InputError names '%s', not the input '%s': %s\n", source.c_str(), file.c_str(), e.what());
      std::abort();
    }
  }
}

}  // namespace hopnav::fuzz
