#pragma once
// Helpers for hopnav's tests: where the shared shape models are, and scratch files.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <unistd.h>

#include "hopnav/core/error.hpp"

namespace hopnav::test {

/// The folder with the real shape models: $HOPNAV_SHAPES_DIR, else ../shared/shapes beside the
/// project root (fixed at configure time).
inline std::filesystem::path shapes_dir() {
  if (const char* env = std::getenv("HOPNAV_SHAPES_DIR"); env != nullptr && *env != '\0') return env;
  return HOPNAV_SHAPES_DIR;
}

/// Path of a shared shape model; the calling test is skipped (with the path in the message) when
/// the file is absent.
#define HOPNAV_SHAPE_OR_SKIP(var, name)                                                        \
  const std::filesystem::path var = ::hopnav::test::shapes_dir() / (name);                     \
  if (!std::filesystem::exists(var)) {                                                         \
    GTEST_SKIP() << "shape data not found: " << var << " (set HOPNAV_SHAPES_DIR)";             \
  }

/// The problem text of the InputError `f` throws ("no error" when it throws none).
inline std::string problem_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.problem();
  }
  return "no error";
}

/// A fresh scratch folder, removed with the object.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("hopnav-") + (info ? info->test_suite_name() : "t") + "-" +
                       (info ? info->name() : "x") + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter()++);
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  static int& counter() {
    static int n = 0;
    return n;
  }
  [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

  /// Writes `text` to a file in the folder and returns its path.
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    const auto p = path_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace hopnav::test
