#include "hopnav/core/file_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include "hopnav/core/error.hpp"
#include "hopnav/core/limits.hpp"

namespace hopnav::core {

namespace fs = std::filesystem;

void require_regular_file(const fs::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw InputError(name, "no such file");
  if (fs::is_directory(status)) throw InputError(name, "is a directory, not a file");
  if (!fs::is_regular_file(status)) throw InputError(name, "is not a regular file");
}

std::string read_file(const fs::path& path, std::uintmax_t max_bytes) {
  const std::string name = path.string();
  require_regular_file(path);
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(name, "cannot read its size: " + ec.message());
  if (size > max_bytes) {
    throw InputError(name, "file of " + std::to_string(size) + " bytes exceeds the limit of " +
                               std::to_string(max_bytes) + " bytes");
  }
  check_input_allocation(name, size, "reading the whole file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name, std::string("cannot open: ") + std::strerror(errno));
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) throw InputError(name, "read failed");
  return bytes;
}

namespace {

fs::path temp_path_for(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  const std::string stem = path.stem().string();
  const std::string tag = ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  // Keep the extension last: some writers (assimp, HDF5 tools) look at it.
  return path.parent_path() / ("." + stem + tag + path.extension().string());
}

void fsync_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void write_file_atomically(const fs::path& path, std::string_view bytes) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) {
      throw InputError(path.string(), std::string("cannot write: ") + std::strerror(errno));
    }
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw InputError(path.string(), "write failed (disk full?)");
  }
  file.commit();
}

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)), temp_(temp_path_for(path_)) {
  const fs::path parent = path_.parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    throw InputError(path_.string(), "folder " + parent.string() + " does not exist");
  }
  if (fs::is_directory(path_, ec)) throw InputError(path_.string(), "is a directory");
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  if (!fs::exists(temp_, ec)) throw InputError(path_.string(), "nothing was written");
  fsync_file(temp_);
  fs::rename(temp_, path_, ec);
  if (ec) throw InputError(path_.string(), "cannot move the finished file into place: " + ec.message());
  committed_ = true;
}

Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> read_points_csv(const fs::path& path) {
  const std::string name = path.string();
  const std::string text = read_file(path);
  std::vector<double> values;
  std::size_t pos = 0, line_number = 0;
  bool header = false;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<std::string> fields;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      std::string field = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      field.erase(0, field.find_first_not_of(" \t"));
      field.erase(field.find_last_not_of(" \t") + 1);
      fields.push_back(field);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (!header) {
      std::string joined;
      for (auto& f : fields) {
        std::transform(f.begin(), f.end(), f.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        joined += (joined.empty() ? "" : ",") + f;
      }
      if (joined != "x,y,z") throw InputError(name, "line " + std::to_string(line_number) + ": expected the header x,y,z");
      header = true;
      continue;
    }
    if (fields.size() != 3) {
      throw InputError(name, "line " + std::to_string(line_number) + ": expected 3 values, found " + std::to_string(fields.size()));
    }
    for (const auto& f : fields) {
      double v = 0.0;
      const char* first = f.data();
      if (!f.empty() && f[0] == '+') ++first;
      const auto [ptr, ec] = std::from_chars(first, f.data() + f.size(), v);
      if (ec != std::errc() || ptr != f.data() + f.size() || f.empty()) {
        throw InputError(name, "line " + std::to_string(line_number) + ": not a number: '" + f.substr(0, 24) + "'");
      }
      if (!std::isfinite(v)) throw InputError(name, "line " + std::to_string(line_number) + ": non-finite value");
      values.push_back(v);
    }
  }
  if (!header) throw InputError(name, "empty file (expected the header x,y,z)");
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points(static_cast<Eigen::Index>(values.size() / 3), 3);
  std::copy(values.begin(), values.end(), points.data());
  return points;
}

void write_csv(const fs::path& path, const std::string& header, const Eigen::MatrixXd& rows) {
  std::string out = header + "\n";
  out.reserve(out.size() + static_cast<std::size_t>(rows.size()) * 24);
  char buffer[32];
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    for (Eigen::Index j = 0; j < rows.cols(); ++j) {
      const int n = std::snprintf(buffer, sizeof buffer, "%.17g", rows(i, j));
      if (j) out += ',';
      out.append(buffer, static_cast<std::size_t>(n));
    }
    out += '\n';
  }
  write_file_atomically(path, out);
}

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  if (!ext.empty() && ext.front() == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace hopnav::core
