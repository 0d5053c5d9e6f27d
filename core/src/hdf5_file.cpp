// The only file that includes HDF5.
#include "hopnav/core/hdf5_file.hpp"

#include <hdf5.h>

#include <filesystem>
#include <mutex>

#include "hopnav/core/error.hpp"
#include "hopnav/core/limits.hpp"
#include "hopnav/core/version.hpp"

namespace hopnav::core {

namespace {

/// HDF5's C library is not thread-safe in Debian's build: every call goes through this lock.
std::recursive_mutex& h5_lock() {
  static std::recursive_mutex m;
  return m;
}

void silence_hdf5() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

/// Closes an HDF5 identifier with the right function when it goes out of scope.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0 && close_) close_(id_);
  }
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  [[nodiscard]] hid_t get() const { return id_; }
  [[nodiscard]] bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

}  // namespace

struct H5File::Impl {
  std::filesystem::path path;
  hid_t file = -1;
  [[noreturn]] void fail(const std::string& what) const { throw InputError(path.string(), what); }
};

H5File::H5File(const std::filesystem::path& path, Mode mode) : impl_(std::make_unique<Impl>()) {
  std::lock_guard lock(h5_lock());
  silence_hdf5();
  impl_->path = path;
  const std::string name = path.string();
  if (mode == Mode::create) {
    impl_->file = H5Fcreate(name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (impl_->file < 0) impl_->fail("cannot create HDF5 file");
  } else {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) impl_->fail("no such file");
    if (std::filesystem::is_directory(path, ec)) impl_->fail("is a directory, not a file");
    if (H5Fis_hdf5(name.c_str()) <= 0) impl_->fail("not an HDF5 file (or it is corrupt)");
    impl_->file = H5Fopen(name.c_str(), mode == Mode::read ? H5F_ACC_RDONLY : H5F_ACC_RDWR, H5P_DEFAULT);
    if (impl_->file < 0) impl_->fail("cannot open HDF5 file (corrupt or locked)");
  }
}

H5File::~H5File() {
  if (impl_ && impl_->file >= 0) {
    std::lock_guard lock(h5_lock());
    H5Fclose(impl_->file);
  }
}
H5File::H5File(H5File&&) noexcept = default;
H5File& H5File::operator=(H5File&&) noexcept = default;

const std::filesystem::path& H5File::path() const { return impl_->path; }

bool H5File::exists(const std::string& name) const {
  std::lock_guard lock(h5_lock());
  if (name == "/") return true;
  // Check each prefix: H5Lexists fails on a missing intermediate group.
  std::size_t pos = 0;
  while ((pos = name.find('/', pos + 1)) != std::string::npos) {
    if (H5Lexists(impl_->file, name.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return H5Lexists(impl_->file, name.c_str(), H5P_DEFAULT) > 0;
}

void H5File::create_group(const std::string& name) {
  std::lock_guard lock(h5_lock());
  if (exists(name)) return;
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle g(H5Gcreate2(impl_->file, name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.valid()) impl_->fail("cannot create group " + name);
}

void H5File::remove(const std::string& name) {
  std::lock_guard lock(h5_lock());
  if (!exists(name)) return;
  if (H5Ldelete(impl_->file, name.c_str(), H5P_DEFAULT) < 0) impl_->fail("cannot remove " + name);
}

namespace {

template <class T>
hid_t native_type();
template <>
hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t native_type<float>() { return H5T_NATIVE_FLOAT; }
template <>
hid_t native_type<std::int32_t>() { return H5T_NATIVE_INT32; }
template <>
hid_t native_type<std::int64_t>() { return H5T_NATIVE_INT64; }
template <>
hid_t native_type<std::uint8_t>() { return H5T_NATIVE_UINT8; }

template <class T>
void write_dataset(const H5File::Impl& impl, const std::string& name, const T* data, const std::vector<std::uint64_t>& shape) {
  std::lock_guard lock(h5_lock());
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  std::uint64_t count = 1;
  for (auto d : shape) count *= d;
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (count * sizeof(T) > 65536 && !dims.empty() && count > 0) {
    // Chunks of about 1 MiB along the first axis, deflate level 4 with byte shuffling.
    std::vector<hsize_t> chunk = dims;
    std::uint64_t row = sizeof(T);
    for (std::size_t i = 1; i < dims.size(); ++i) row *= dims[i];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], (1u << 20) / std::max<std::uint64_t>(row, 1)));
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), 4);
  }
  Handle set(H5Dcreate2(impl.file, name.c_str(), native_type<T>(), space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT), H5Dclose);
  if (!set.valid()) impl.fail("cannot create dataset " + name + " (does it exist already?)");
  if (count > 0 && H5Dwrite(set.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    impl.fail("cannot write dataset " + name + " (disk full?)");
  }
}

/// A dataset's declared size must be backed by the file before anything is allocated for it:
/// an uncompressed dataset stores every byte it declares; a compressed one can be at most 1032
/// times smaller (deflate's limit), plus chunk overhead; neither can be larger than the file.
void check_stored_size(const H5File::Impl& impl, const std::string& name, hid_t set, hid_t type, std::uint64_t count) {
  const std::uint64_t declared = saturating_mul(count, H5Tget_size(type));
  if (declared == 0) return;
  const auto stored = static_cast<std::uint64_t>(H5Dget_storage_size(set));
  std::error_code ec;
  const auto file_bytes = static_cast<std::uint64_t>(std::filesystem::file_size(impl.path, ec));
  Handle plist(H5Dget_create_plist(set), H5Pclose);
  const int filters = plist.valid() ? H5Pget_nfilters(plist.get()) : -1;
  if (filters < 0) impl.fail("dataset " + name + " has an unreadable layout (corrupt file?)");
  const bool backed = filters == 0 ? stored >= declared : saturating_mul(stored, 1032) + 65536 >= declared;
  if (!backed || (!ec && stored > file_bytes)) {
    impl.fail("dataset " + name + " declares " + std::to_string(declared) + " bytes but the file holds " + std::to_string(stored) +
              " for it (truncated or corrupt file)");
  }
}

template <class T>
std::vector<T> read_dataset(const H5File::Impl& impl, const std::string& name, std::vector<std::uint64_t>* shape_out) {
  std::lock_guard lock(h5_lock());
  Handle set(H5Dopen2(impl.file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.valid()) impl.fail("missing dataset " + name);
  Handle type(H5Dget_type(set.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) impl.fail("dataset " + name + " is not numeric");
  Handle space(H5Dget_space(set.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > 8) impl.fail("dataset " + name + " has an unreadable shape");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  std::uint64_t count = 1;
  for (auto d : dims) count = saturating_mul(count, d);
  check_stored_size(impl, name, set.get(), type.get(), count);
  check_input_allocation(impl.path.string(), saturating_mul(count, sizeof(T)), "dataset " + name);
  std::vector<T> out(static_cast<std::size_t>(count));
  if (count > 0 && H5Dread(set.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
    impl.fail("cannot read dataset " + name + " (corrupt file?)");
  }
  if (shape_out) shape_out->assign(dims.begin(), dims.end());
  return out;
}

Handle open_object(const H5File::Impl& impl, const std::string& object) {
  Handle h(H5Oopen(impl.file, object.c_str(), H5P_DEFAULT), H5Oclose);
  if (!h.valid()) impl.fail("missing object " + object);
  return h;
}

/// The attribute `name` on `object`, and its type; invalid handles when either is missing (the
/// caller holds the HDF5 lock).
struct OpenAttribute {
  Handle attr, type;
};
OpenAttribute open_attribute(const H5File& file, const H5File::Impl& impl, const std::string& object, const std::string& name) {
  OpenAttribute a;
  if (!file.exists(object)) return a;
  Handle obj = open_object(impl, object);
  if (H5Aexists(obj.get(), name.c_str()) <= 0) return a;
  a.attr = Handle(H5Aopen(obj.get(), name.c_str(), H5P_DEFAULT), H5Aclose);
  a.type = Handle(H5Aget_type(a.attr.get()), H5Tclose);
  return a;
}

void replace_attribute(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
}

}  // namespace

void H5File::write(const std::string& name, const double* data, const std::vector<std::uint64_t>& shape) { write_dataset(*impl_, name, data, shape); }
void H5File::write(const std::string& name, const float* data, const std::vector<std::uint64_t>& shape) { write_dataset(*impl_, name, data, shape); }
void H5File::write(const std::string& name, const std::int32_t* data, const std::vector<std::uint64_t>& shape) { write_dataset(*impl_, name, data, shape); }
void H5File::write(const std::string& name, const std::int64_t* data, const std::vector<std::uint64_t>& shape) { write_dataset(*impl_, name, data, shape); }
void H5File::write(const std::string& name, const std::uint8_t* data, const std::vector<std::uint64_t>& shape) { write_dataset(*impl_, name, data, shape); }

std::vector<std::uint64_t> H5File::shape(const std::string& name) const {
  std::lock_guard lock(h5_lock());
  Handle set(H5Dopen2(impl_->file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.valid()) impl_->fail("missing dataset " + name);
  Handle space(H5Dget_space(set.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > 8) impl_->fail("dataset " + name + " has an unreadable shape");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return {dims.begin(), dims.end()};
}

std::vector<double> H5File::read_doubles(const std::string& name, std::vector<std::uint64_t>* shape) const { return read_dataset<double>(*impl_, name, shape); }
std::vector<float> H5File::read_floats(const std::string& name, std::vector<std::uint64_t>* shape) const { return read_dataset<float>(*impl_, name, shape); }
std::vector<std::int32_t> H5File::read_int32(const std::string& name, std::vector<std::uint64_t>* shape) const { return read_dataset<std::int32_t>(*impl_, name, shape); }
std::vector<std::int64_t> H5File::read_int64(const std::string& name, std::vector<std::uint64_t>* shape) const { return read_dataset<std::int64_t>(*impl_, name, shape); }
std::vector<std::uint8_t> H5File::read_uint8(const std::string& name, std::vector<std::uint64_t>* shape) const { return read_dataset<std::uint8_t>(*impl_, name, shape); }

void H5File::set_attribute(const std::string& object, const std::string& name, const std::string& value) {
  std::lock_guard lock(h5_lock());
  Handle obj = open_object(*impl_, object);
  replace_attribute(obj.get(), name);
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  if (!attr.valid() || H5Awrite(attr.get(), type.get(), padded.data()) < 0) impl_->fail("cannot write attribute " + object + "@" + name);
}

void H5File::set_attribute(const std::string& object, const std::string& name, double value) {
  set_attribute(object, name, std::vector<double>{value});
}

void H5File::set_attribute(const std::string& object, const std::string& name, std::int64_t value) {
  std::lock_guard lock(h5_lock());
  Handle obj = open_object(*impl_, object);
  replace_attribute(obj.get(), name);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj.get(), name.c_str(), H5T_NATIVE_INT64, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.valid() || H5Awrite(attr.get(), H5T_NATIVE_INT64, &value) < 0) impl_->fail("cannot write attribute " + object + "@" + name);
}

void H5File::set_attribute(const std::string& object, const std::string& name, const std::vector<double>& value) {
  std::lock_guard lock(h5_lock());
  Handle obj = open_object(*impl_, object);
  replace_attribute(obj.get(), name);
  Handle space = value.size() == 1 ? Handle(H5Screate(H5S_SCALAR), H5Sclose) : [&] {
    const hsize_t n = value.size();
    return Handle(H5Screate_simple(1, &n, nullptr), H5Sclose);
  }();
  Handle attr(H5Acreate2(obj.get(), name.c_str(), H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.valid() || H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, value.data()) < 0) impl_->fail("cannot write attribute " + object + "@" + name);
}

std::optional<std::string> H5File::string_attribute(const std::string& object, const std::string& name) const {
  std::lock_guard lock(h5_lock());
  const auto [attr, type] = open_attribute(*this, *impl_, object, name);
  if (!attr.valid()) return std::nullopt;
  if (H5Tget_class(type.get()) != H5T_STRING) return std::nullopt;
  if (H5Tis_variable_str(type.get()) > 0) {
    char* text = nullptr;
    Handle memtype(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(memtype.get(), H5T_VARIABLE);
    if (H5Aread(attr.get(), memtype.get(), &text) < 0 || !text) return std::nullopt;
    std::string out(text);
    H5free_memory(text);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size > (1u << 24)) return std::nullopt;
  std::string out(size, '\0');
  if (H5Aread(attr.get(), type.get(), out.data()) < 0) return std::nullopt;
  out.resize(out.find('\0') == std::string::npos ? out.size() : out.find('\0'));
  return out;
}

std::optional<std::vector<double>> H5File::doubles_attribute(const std::string& object, const std::string& name) const {
  std::lock_guard lock(h5_lock());
  const auto [attr, type] = open_attribute(*this, *impl_, object, name);
  if (!attr.valid()) return std::nullopt;
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) return std::nullopt;
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n <= 0 || n > (1 << 20)) return std::nullopt;
  std::vector<double> out(static_cast<std::size_t>(n));
  if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, out.data()) < 0) return std::nullopt;
  return out;
}

std::optional<double> H5File::double_attribute(const std::string& object, const std::string& name) const {
  auto v = doubles_attribute(object, name);
  if (!v || v->size() != 1) return std::nullopt;
  return v->front();
}

std::optional<std::int64_t> H5File::int_attribute(const std::string& object, const std::string& name) const {
  std::lock_guard lock(h5_lock());
  const auto [attr, type] = open_attribute(*this, *impl_, object, name);
  if (!attr.valid()) return std::nullopt;
  if (H5Tget_class(type.get()) != H5T_INTEGER) return std::nullopt;
  std::int64_t v = 0;
  if (H5Aread(attr.get(), H5T_NATIVE_INT64, &v) < 0) return std::nullopt;
  return v;
}

void H5File::flush() {
  std::lock_guard lock(h5_lock());
  H5Fflush(impl_->file, H5F_SCOPE_GLOBAL);
}

namespace {

std::string hyphenated(std::string words) {
  for (char& c : words) {
    if (c == ' ') c = '-';
  }
  return words;
}

}  // namespace

void stamp_format(H5File& file, const FileFormat& format, const std::string& object) {
  file.set_attribute(object, "format", format.name);
  file.set_attribute(object, "format_version", format.version);
  file.set_attribute(object, "hopnav_version", std::string(hopnav::kVersion));
}

void check_format(const H5File& file, const FileFormat& format, const std::string& object) {
  const std::string name = file.path().string();
  const bool root = object == "/";
  if (file.string_attribute(object, "format").value_or("") != format.name) {
    throw InputError(name, (root ? "not a hopnav " : object + " is not a hopnav ") + format.kind + format.hint);
  }
  if (file.int_attribute(object, "format_version").value_or(0) != format.version) {
    const auto found = file.int_attribute(object, "format_version").value_or(0);
    throw InputError(name, (root ? "" : object + ": ") + "unsupported " + hyphenated(format.kind) + " version " + std::to_string(found) +
                               " (this hopnav reads " + std::to_string(format.version) + ")" + format.hint);
  }
}

Eigen::MatrixXd read_matrix(const H5File& file, const std::string& name, Eigen::Index rows, Eigen::Index cols) {
  std::vector<std::uint64_t> shape;
  const std::vector<double> v = file.read_doubles(name, &shape);
  const std::uint64_t stored_cols = shape.size() == 2 ? shape[1] : 1;
  if (shape.empty() || shape.size() > 2 || (rows >= 0 && shape[0] != static_cast<std::uint64_t>(rows)) ||
      (cols >= 0 && stored_cols != static_cast<std::uint64_t>(cols))) {
    throw InputError(file.path().string(), name + " has the wrong shape");
  }
  const Eigen::MatrixXd m = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      v.data(), static_cast<Eigen::Index>(shape[0]), static_cast<Eigen::Index>(stored_cols));
  if (!m.allFinite()) throw InputError(file.path().string(), name + " holds non-finite values");
  return m;
}

}  // namespace hopnav::core
