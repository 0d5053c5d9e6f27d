#pragma once
/// A small, typed wrapper over the HDF5 C library for hopnav's data files (body files, datasets,
/// policies). No HDF5 type appears here. Every failure is an InputError naming the file and the
/// object; HDF5's own error printing is silenced.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace hopnav::core {

class H5File {
 public:
  enum class Mode {
    read,      ///< existing file, read only
    create,    ///< new file (truncates an existing one)
    readwrite  ///< existing file, read and write
  };
  H5File(const std::filesystem::path& path, Mode mode);
  ~H5File();
  H5File(H5File&&) noexcept;
  H5File& operator=(H5File&&) noexcept;
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const;
  /// True when an object (group or dataset) exists at `name` ("/a/b/c").
  [[nodiscard]] bool exists(const std::string& name) const;
  /// Creates the group and any missing parents.
  void create_group(const std::string& name);
  /// Unlinks a group or dataset (no-op when absent). The space is reclaimed only by h5repack.
  void remove(const std::string& name);

  /// Writes a dataset of the given shape (row-major), replacing nothing: the name must be new.
  /// Missing parent groups are created. Datasets above 64 KiB are chunked and deflate-compressed.
  void write(const std::string& name, const double* data, const std::vector<std::uint64_t>& shape);
  void write(const std::string& name, const float* data, const std::vector<std::uint64_t>& shape);
  void write(const std::string& name, const std::int32_t* data, const std::vector<std::uint64_t>& shape);
  void write(const std::string& name, const std::int64_t* data, const std::vector<std::uint64_t>& shape);
  void write(const std::string& name, const std::uint8_t* data, const std::vector<std::uint64_t>& shape);

  /// Shape of a dataset; throws InputError when it is missing.
  [[nodiscard]] std::vector<std::uint64_t> shape(const std::string& name) const;
  /// Reads a whole dataset, converted to the requested type; `shape` receives its shape. Throws
  /// InputError when it is missing or not numeric.
  std::vector<double> read_doubles(const std::string& name, std::vector<std::uint64_t>* shape = nullptr) const;
  std::vector<float> read_floats(const std::string& name, std::vector<std::uint64_t>* shape = nullptr) const;
  std::vector<std::int32_t> read_int32(const std::string& name, std::vector<std::uint64_t>* shape = nullptr) const;
  std::vector<std::int64_t> read_int64(const std::string& name, std::vector<std::uint64_t>* shape = nullptr) const;
  std::vector<std::uint8_t> read_uint8(const std::string& name, std::vector<std::uint64_t>* shape = nullptr) const;

  /// Attributes on an existing object (group or dataset; "/" is the file).
  void set_attribute(const std::string& object, const std::string& name, const std::string& value);
  void set_attribute(const std::string& object, const std::string& name, double value);
  void set_attribute(const std::string& object, const std::string& name, std::int64_t value);
  void set_attribute(const std::string& object, const std::string& name, const std::vector<double>& value);
  [[nodiscard]] std::optional<std::string> string_attribute(const std::string& object, const std::string& name) const;
  [[nodiscard]] std::optional<double> double_attribute(const std::string& object, const std::string& name) const;
  [[nodiscard]] std::optional<std::int64_t> int_attribute(const std::string& object, const std::string& name) const;
  [[nodiscard]] std::optional<std::vector<double>> doubles_attribute(const std::string& object, const std::string& name) const;

  /// Flushes everything written so far to disk.
  void flush();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// What kind of hopnav file (or group in one) an object is: stamped on it by stamp_format,
/// required by check_format.
struct FileFormat {
  std::string name;          ///< the "format" attribute, e.g. "hopnav-body"
  std::int64_t version = 1;  ///< the "format_version" attribute
  std::string kind;          ///< in messages, e.g. "body file" ("not a hopnav body file")
  std::string hint;          ///< appended to the "not a" and "unsupported version" messages, e.g. " (run hopnav preprocess)"
};

/// Writes the attributes format, format_version and hopnav_version (the writing hopnav's
/// version) on `object` ("/" is the file), which must exist.
void stamp_format(H5File& file, const FileFormat& format, const std::string& object = "/");

/// Throws InputError naming the file unless `object` carries `format`'s name ("not a hopnav
/// <kind>", or "<object> is not a hopnav <kind>" below the root) and version ("unsupported
/// <kind> version", words joined by '-').
void check_format(const H5File& file, const FileFormat& format, const std::string& object = "/");

/// Writes `m` as a rows × cols dataset, row-major on disk whatever `m`'s storage order (scalars:
/// those H5File::write takes).
template <class Derived>
void write_matrix(H5File& file, const std::string& name, const Eigen::DenseBase<Derived>& m) {
  using Scalar = typename Derived::Scalar;
  const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
  file.write(name, r.data(), {static_cast<std::uint64_t>(r.rows()), static_cast<std::uint64_t>(r.cols())});
}

/// A dataset of one or two dimensions as a matrix of doubles (one dimension: one column),
/// checked before anything is copied: `rows` / `cols` negative means any, else the dataset must
/// have exactly that many ("<name> has the wrong shape"), and every value must be finite
/// ("<name> holds non-finite values"). InputError names the file.
Eigen::MatrixXd read_matrix(const H5File& file, const std::string& name, Eigen::Index rows = -1, Eigen::Index cols = -1);

}  // namespace hopnav::core
