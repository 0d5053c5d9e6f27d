#pragma once
/// Reading whole files with clear errors, and writing files atomically (temp file + rename), so
/// that an interrupted run never leaves a half-written output behind.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include <Eigen/Core>

namespace hopnav::core {

/// Reads a regular file into memory. Throws InputError naming the file when it is missing, is a
/// directory or special file, cannot be read, or is larger than `max_bytes`.
std::string read_file(const std::filesystem::path& path,
                      std::uintmax_t max_bytes = std::uintmax_t{16} << 30);

/// Throws InputError naming the file unless it exists and is a regular file.
void require_regular_file(const std::filesystem::path& path);

/// Writes `bytes` to `path` atomically: to a temporary file in the same folder, flushed, then
/// renamed over `path`. On failure `path` is untouched and the temporary is removed. Throws
/// InputError (unwritable destination).
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

/// A temporary file beside `path` that becomes `path` only on commit(); removed when destroyed
/// uncommitted. For writers (HDF5, libraries that want a file name) that cannot write to memory.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Where to write now (same folder and extension as the final path).
  [[nodiscard]] const std::filesystem::path& temp_path() const { return temp_; }
  /// Renames the temporary over the final path. Throws InputError when that fails.
  void commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

/// Reads a CSV of points with the header `x,y,z` (any case, spaces allowed), one point per row, in
/// metres. Throws InputError naming the file and line for a missing/wrong header, a short row,
/// a non-number or a non-finite value.
Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> read_points_csv(const std::filesystem::path& path);

/// Writes a CSV atomically: the header line, then one row per matrix row, every number with
/// full double precision (%.17g).
void write_csv(const std::filesystem::path& path, const std::string& header, const Eigen::MatrixXd& rows);

/// Lower-case extension without the dot ("OBJ" → "obj"; "" when none).
std::string lower_extension(const std::filesystem::path& path);

}  // namespace hopnav::core
