#pragma once
// Structure-aware mutation of hopnav's HDF5 files for the fuzz targets: the fuzzer's bytes are
// read as a short program of edits applied to a valid template file (written by `hopnav`), so
// that every mutated file is valid HDF5 whose dataset shapes, counts, indices, types and
// attribute values are wrong in ways a crafted file could be — what hopnav's readers must bound.
// (Byte flips of the file itself mostly exercise zlib and HDF5, not hopnav.)
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::fuzz {

/// A template file and what it holds.
struct H5Template {
  std::string bytes;                                           ///< the whole file
  std::vector<std::string> datasets;                           ///< full paths
  std::vector<std::pair<std::string, std::string>> attributes;  ///< (object, name)
  std::vector<std::string> strings;                            ///< every string attribute value
};

namespace detail {

inline herr_t visit_object(hid_t, const char* name, const H5O_info_t* info, void* data) {
  auto* t = static_cast<H5Template*>(data);
  const std::string path = std::string(name) == "." ? "/" : "/" + std::string(name);
  if (info->type == H5O_TYPE_DATASET) t->datasets.push_back(path);
  return 0;
}

struct AttrVisit {
  H5Template* t;
  std::string object;
};

inline herr_t visit_attribute(hid_t obj, const char* name, const H5A_info_t*, void* data) {
  auto* v = static_cast<AttrVisit*>(data);
  v->t->attributes.emplace_back(v->object, name);
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  if (H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) <= 0) {
    std::string s(H5Tget_size(type), '\0');
    H5Aread(a, type, s.data());
    s.resize(std::strlen(s.c_str()));
    v->t->strings.push_back(s);
  }
  H5Tclose(type);
  H5Aclose(a);
  return 0;
}

inline herr_t visit_for_attributes(hid_t file, const char* name, const H5O_info_t*, void* data) {
  auto* t = static_cast<H5Template*>(data);
  const std::string path = std::string(name) == "." ? "/" : "/" + std::string(name);
  const hid_t obj = H5Oopen(file, path.c_str(), H5P_DEFAULT);
  AttrVisit v{t, path};
  hsize_t index = 0;
  H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &index, visit_attribute, &v);
  H5Oclose(obj);
  return 0;
}

/// Special values that readers must bound: sign, zero, type limits, counts ± 1, non-finite.
inline double special(std::uint8_t pick, std::uint32_t raw, double count) {
  switch (pick % 20) {
    case 0: return 0.0;
    case 1: return -1.0;
    case 2: return 1.0;
    case 3: return 7.0;
    case 4: return 8.0;
    case 5: return -8.0;
    case 6: return -2147483648.0;
    case 7: return 2147483647.0;
    case 8: return -2147483647.0;
    case 9: return count;
    case 10: return count - 1.0;
    case 11: return std::numeric_limits<double>::quiet_NaN();
    case 12: return std::numeric_limits<double>::infinity();
    case 13: return -std::numeric_limits<double>::infinity();
    case 14: return 1e300;
    case 15: return 0.5;
    case 16: return 1e-300;
    case 17: return static_cast<double>(raw);
    case 18: return static_cast<double>(static_cast<std::int32_t>(raw));
    default: return 4294967296.0;
  }
}

/// A dataset read whole: its native type's class and size, shape, values as doubles.
struct Data {
  bool integer = false;
  std::size_t size = 8;
  std::vector<hsize_t> dims;
  std::vector<double> values;
};

inline bool read_data(hid_t file, const std::string& name, Data& d) {
  const hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (set < 0) return false;
  const hid_t type = H5Dget_type(set);
  const hid_t space = H5Dget_space(set);
  d.integer = H5Tget_class(type) == H5T_INTEGER;
  d.size = H5Tget_size(type);
  const int rank = H5Sget_simple_extent_ndims(space);
  d.dims.assign(static_cast<std::size_t>(std::max(rank, 0)), 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, d.dims.data(), nullptr);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  d.values.assign(n, 0.0);
  const bool ok = n == 0 || H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()) >= 0;
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(set);
  return ok;
}

/// Replaces dataset `name` by `d` (deflated in chunks like hopnav's writer when above 64 KiB).
inline void write_data(hid_t file, const std::string& name, const Data& d) {
  H5Ldelete(file, name.c_str(), H5P_DEFAULT);
  const hid_t mem = d.integer ? (d.size <= 1 ? H5T_NATIVE_UINT8 : d.size <= 4 ? H5T_NATIVE_INT32 : H5T_NATIVE_INT64) : H5T_NATIVE_DOUBLE;
  const hid_t space = H5Screate_simple(static_cast<int>(d.dims.size()), d.dims.data(), nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (d.values.size() * 8 > 65536 && !d.dims.empty() && d.dims[0] > 0) {
    std::vector<hsize_t> chunk = d.dims;
    chunk[0] = std::max<hsize_t>(1, chunk[0] / 4);
    H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 1);
  }
  const hid_t set = H5Dcreate2(file, name.c_str(), mem, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (set >= 0 && !d.values.empty()) {
    if (d.integer) {
      std::vector<std::int64_t> v(d.values.size());
      for (std::size_t i = 0; i < v.size(); ++i) {
        const double x = d.values[i];
        v[i] = std::isfinite(x) ? static_cast<std::int64_t>(std::clamp(x, -9.2e18, 9.2e18)) : 0;
      }
      H5Dwrite(set, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    } else {
      H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data());
    }
  }
  if (set >= 0) H5Dclose(set);
  H5Pclose(dcpl);
  H5Sclose(space);
}

inline void set_number_attribute(hid_t file, const std::string& object, const std::string& name, const std::vector<double>& v, bool integer) {
  const hid_t obj = H5Oopen(file, object.c_str(), H5P_DEFAULT);
  if (obj < 0) return;
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  const hsize_t n = v.size();
  const hid_t space = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t type = integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
  const hid_t a = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0 && n > 0) {
    if (integer) {
      std::vector<std::int64_t> w(v.size());
      for (std::size_t i = 0; i < w.size(); ++i) w[i] = std::isfinite(v[i]) ? static_cast<std::int64_t>(std::clamp(v[i], -9.2e18, 9.2e18)) : -1;
      H5Awrite(a, H5T_NATIVE_INT64, w.data());
    } else {
      H5Awrite(a, H5T_NATIVE_DOUBLE, v.data());
    }
  }
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  H5Oclose(obj);
}

inline void set_string_attribute(hid_t file, const std::string& object, const std::string& name, const std::string& value) {
  const hid_t obj = H5Oopen(file, object.c_str(), H5P_DEFAULT);
  if (obj < 0) return;
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, std::max<std::size_t>(value.size(), 1));
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  if (a >= 0) {
    H5Awrite(a, type, padded.data());
    H5Aclose(a);
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Oclose(obj);
}

/// Recomputes the digests a body file stores of its meshes, so that a mutated mesh is not simply
/// refused by its digest and reaches what reads it next.
inline void restamp_digests(hid_t file) {
  auto digest_of = [&](const std::string& group, std::string& digest, std::int64_t& faces) {
    Data v, f;
    if (!read_data(file, group + "/vertices", v) || !read_data(file, group + "/faces", f)) return false;
    if (v.dims.size() != 2 || v.dims[1] != 3 || f.dims.size() != 2 || f.dims[1] != 3) return false;
    mesh::TriMesh m;
    m.vertices.resize(static_cast<Eigen::Index>(v.dims[0]), 3);
    m.faces.resize(static_cast<Eigen::Index>(f.dims[0]), 3);
    std::copy(v.values.begin(), v.values.end(), m.vertices.data());
    for (std::size_t i = 0; i < f.values.size(); ++i) m.faces.data()[i] = static_cast<std::int32_t>(std::clamp(f.values[i], -2e9, 2e9));
    digest = mesh::mesh_digest(m);
    faces = m.num_faces();
    return true;
  };
  std::string body, gravity;
  std::int64_t body_faces = 0, gravity_faces = 0;
  if (!digest_of("/body", body, body_faces)) return;
  set_string_attribute(file, "/body", "source_digest", body);
  const bool has_gravity = digest_of("/gravity/mesh", gravity, gravity_faces);
  if (has_gravity) {
    set_string_attribute(file, "/body", "gravity_digest", gravity);
    set_number_attribute(file, "/body", "gravity_faces", {static_cast<double>(gravity_faces)}, true);
  }
  if (H5Lexists(file, "/gravity", H5P_DEFAULT) > 0 && H5Lexists(file, "/gravity/cached_field", H5P_DEFAULT) > 0) {
    set_string_attribute(file, "/gravity/cached_field", "mesh_digest", has_gravity ? gravity : body);
    set_string_attribute(file, "/gravity/cached_field", "surface_digest", body);
  }
}

}  // namespace detail

/// Reads `path` as a template. Returns false when it is not readable HDF5.
inline bool load_template(const std::filesystem::path& path, H5Template& t) {
  std::ifstream in(path, std::ios::binary);
  t.bytes.assign(std::istreambuf_iterator<char>(in), {});
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0 || t.bytes.empty()) return false;
  H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, detail::visit_object, &t, H5O_INFO_BASIC);
  H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, detail::visit_for_attributes, &t, H5O_INFO_BASIC);
  H5Fclose(file);
  return !t.datasets.empty();
}

/// Writes the template to `out` and applies the edits the fuzzer's bytes describe: records of 12
/// bytes (operation, target, index, value, extra), at most 8 of them; a last byte with bit 0 set
/// restamps the mesh digests afterwards.
inline void mutate(const H5Template& t, const std::filesystem::path& out, const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream f(out, std::ios::binary | std::ios::trunc);
    f.write(t.bytes.data(), static_cast<std::streamsize>(t.bytes.size()));
  }
  const hid_t file = H5Fopen(out.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) return;
  constexpr std::size_t kRecord = 12;
  for (std::size_t r = 0; r + kRecord <= size && r < 8 * kRecord; r += kRecord) {
    const std::uint8_t* p = data + r;
    const std::uint8_t op = p[0] % 10;
    const std::uint16_t target = static_cast<std::uint16_t>(p[1] | (p[2] << 8));
    std::uint32_t index = 0, raw = 0;
    std::memcpy(&index, p + 3, 4);
    std::memcpy(&raw, p + 7, 4);
    const std::uint8_t pick = p[11];
    if (op <= 4) {
      const std::string& name = t.datasets[target % t.datasets.size()];
      detail::Data d;
      if (!detail::read_data(file, name, d)) continue;
      const double count = d.dims.empty() ? 0.0 : static_cast<double>(d.dims[0]);
      switch (op) {
        case 0:  // one element set to a special value
          if (!d.values.empty()) d.values[index % d.values.size()] = detail::special(pick, raw, count);
          break;
        case 1:  // one element copied from another (a link to an earlier block, say)
          if (!d.values.empty()) d.values[index % d.values.size()] = d.values[raw % d.values.size()];
          break;
        case 2: {  // rows cut or added (copies of the last row)
          if (d.dims.empty()) break;
          std::size_t row = d.values.size() / std::max<hsize_t>(d.dims[0], 1);
          const std::size_t rows = pick & 1 ? d.dims[0] + 1 + index % 4 : (d.dims[0] ? index % d.dims[0] : 0);
          std::vector<double> v(rows * row, 0.0);
          for (std::size_t i = 0; i < v.size(); ++i) v[i] = d.values.empty() ? 0.0 : d.values[std::min(i, d.values.size() - 1)];
          d.values = std::move(v);
          d.dims[0] = rows;
          break;
        }
        case 3:  // another shape for the same values
          if (pick & 1) d.dims = {static_cast<hsize_t>(d.values.size())};
          else if (d.values.size() % 2 == 0) d.dims = {static_cast<hsize_t>(d.values.size() / 2), 2};
          break;
        case 4:  // another type
          d.integer = !d.integer;
          d.size = d.integer ? (pick & 1 ? 1 : 4) : 8;
          break;
      }
      detail::write_data(file, name, d);
    } else if (op == 5) {  // a dataset removed
      H5Ldelete(file, t.datasets[target % t.datasets.size()].c_str(), H5P_DEFAULT);
    } else if (!t.attributes.empty()) {
      const auto& [object, name] = t.attributes[target % t.attributes.size()];
      if (op == 6) {  // a numeric attribute (or one element of it) set to a special value
        const hid_t obj = H5Oopen(file, object.c_str(), H5P_DEFAULT);
        if (obj < 0) continue;
        std::vector<double> v;
        bool integer = false;
        if (H5Aexists(obj, name.c_str()) > 0) {
          const hid_t a = H5Aopen(obj, name.c_str(), H5P_DEFAULT);
          const hid_t type = H5Aget_type(a);
          const hid_t space = H5Aget_space(a);
          const H5T_class_t cls = H5Tget_class(type);
          integer = cls == H5T_INTEGER;
          if (cls == H5T_INTEGER || cls == H5T_FLOAT) {
            v.resize(static_cast<std::size_t>(std::max<hssize_t>(H5Sget_simple_extent_npoints(space), 1)));
            H5Aread(a, H5T_NATIVE_DOUBLE, v.data());
          }
          H5Sclose(space);
          H5Tclose(type);
          H5Aclose(a);
        }
        H5Oclose(obj);
        if (v.empty()) v = {0.0};
        v[index % v.size()] = detail::special(pick, raw, v[index % v.size()]);
        if (pick & 0x80) v.resize(std::max<std::size_t>(1, v.size() - 1));
        detail::set_number_attribute(file, object, name, v, integer && !(pick & 0x40));
      } else if (op == 7) {  // a string attribute replaced by another string of the file, cut, or emptied
        std::string s = t.strings.empty() ? std::string() : t.strings[raw % t.strings.size()];
        if (pick & 1) s = s.substr(0, index % (s.size() + 1));
        detail::set_string_attribute(file, object, name, s);
      } else if (op == 8) {  // an attribute removed
        const hid_t obj = H5Oopen(file, object.c_str(), H5P_DEFAULT);
        if (obj >= 0) {
          H5Adelete(obj, name.c_str());
          H5Oclose(obj);
        }
      } else {  // an attribute of the wrong kind
        detail::set_string_attribute(file, object, name, "1");
      }
    }
  }
  if (size % kRecord != 0 && (data[size - 1] & 1)) detail::restamp_digests(file);
  H5Fclose(file);
}

}  // namespace hopnav::fuzz
