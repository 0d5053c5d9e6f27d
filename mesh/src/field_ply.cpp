// Binary PLY with named per-vertex scalar fields (save_ply_with_fields / load_ply_with_fields).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>

#include "hopnav/mesh/error.hpp"
#include "hopnav/mesh/file_io.hpp"
#include "hopnav/mesh/textured_export.hpp"

namespace hopnav::mesh {
namespace {

static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");

bool is_identifier(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return !std::isdigit(static_cast<unsigned char>(s[0]));
}

template <typename T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

/// Sizes of PLY scalar types by name (both the old and the sized spellings).
int type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

double read_scalar(const char* p, const std::string& t) {
  if (t == "char" || t == "int8") return static_cast<double>(*reinterpret_cast<const std::int8_t*>(p));
  if (t == "uchar" || t == "uint8") return static_cast<double>(*reinterpret_cast<const std::uint8_t*>(p));
  auto get = [p]<typename T>(T) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  if (t == "short" || t == "int16") return get(std::int16_t{});
  if (t == "ushort" || t == "uint16") return get(std::uint16_t{});
  if (t == "int" || t == "int32") return get(std::int32_t{});
  if (t == "uint" || t == "uint32") return get(std::uint32_t{});
  if (t == "float" || t == "float32") return get(float{});
  return get(double{});
}

}  // namespace

void save_ply_with_fields(const TriMesh& mesh, const VertexFieldTable& fields, const std::filesystem::path& path) {
  if (fields.values.rows() != mesh.num_vertices() || fields.values.cols() != static_cast<Eigen::Index>(fields.names.size())) {
    throw InputError(path.string(), "fields must be one row per vertex and one column per name");
  }
  for (const std::string& n : fields.names) {
    if (!is_identifier(n) || n == "x" || n == "y" || n == "z") throw InputError(path.string(), "bad PLY property name '" + n + "'");
  }
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment hopnav: body frame, metres; fields per vertex (units in docs/formats.md)\n"
         << "element vertex " << mesh.num_vertices() << "\nproperty float x\nproperty float y\nproperty float z\n";
  for (const std::string& n : fields.names) header << "property float " << n << "\n";
  header << "element face " << mesh.num_faces() << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string out = header.str();
  out.reserve(out.size() + static_cast<std::size_t>(mesh.num_vertices()) * (12 + 4 * fields.names.size()) +
              static_cast<std::size_t>(mesh.num_faces()) * 13);
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    for (int k = 0; k < 3; ++k) put(out, static_cast<float>(mesh.vertices(i, k)));
    for (Eigen::Index c = 0; c < fields.values.cols(); ++c) put(out, static_cast<float>(fields.values(i, c)));
  }
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    put(out, std::uint8_t{3});
    for (int k = 0; k < 3; ++k) put(out, static_cast<std::int32_t>(mesh.faces(f, k)));
  }
  write_file_atomically(path, out);
}

TriMesh load_ply_with_fields(const std::filesystem::path& path, VertexFieldTable& fields) {
  const std::string bytes = read_file(path);
  const std::string where = path.string();
  std::size_t end = bytes.find("end_header\n");
  std::size_t header_end = end + std::strlen("end_header\n");
  if (const std::size_t crlf = bytes.find("end_header\r\n"); crlf != std::string::npos && crlf < end) {
    end = crlf;
    header_end = crlf + std::strlen("end_header\r\n");
  }
  if (bytes.rfind("ply", 0) != 0 || end == std::string::npos) throw InputError(where, "not a PLY file (no ply/end_header)");
  std::string head = bytes.substr(0, end);
  head.erase(std::remove(head.begin(), head.end(), '\r'), head.end());
  std::istringstream header(head);
  std::string line, format;
  struct Element {
    std::string name;
    long long count = 0;
    std::vector<std::pair<std::string, std::string>> props;  // (type, name); list: type "list:<count>:<index>"
  };
  std::vector<Element> elements;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> format;
    } else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw InputError(where, "bad element line '" + line + "'");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw InputError(where, "property before any element");
      std::string type, name;
      ls >> type;
      if (type == "list") {
        std::string count_type, index_type;
        ls >> count_type >> index_type >> name;
        type = "list:" + count_type + ":" + index_type;
      } else {
        ls >> name;
      }
      elements.back().props.emplace_back(type, name);
    }
  }
  if (format != "binary_little_endian" && format != "ascii") throw InputError(where, "unsupported PLY format '" + format + "'");
  const bool ascii = format == "ascii";
  std::size_t pos = header_end;
  // Every count must fit the bytes left (at least one byte, or one ASCII digit and a separator,
  // per value), and every property type must be known: hostile headers fail here, not in resize.
  for (const Element& e : elements) {
    if (e.count > 0 && e.props.empty()) throw InputError(where, "element '" + e.name + "' has no properties");
    std::size_t min_bytes = 0;
    for (const auto& [type, name] : e.props) {
      std::string scalar_type = type;
      if (type.rfind("list:", 0) == 0) scalar_type = type.substr(5, type.find(':', 5) - 5);
      const int size = type_size(scalar_type);
      if (size == 0) throw InputError(where, "unknown PLY type in '" + type + "'");
      if (type.rfind("list:", 0) == 0 && type_size(type.substr(type.find(':', 5) + 1)) == 0) throw InputError(where, "unknown PLY type in '" + type + "'");
      min_bytes += ascii ? 2 : static_cast<std::size_t>(size);
    }
    if (e.count > 0 && static_cast<double>(e.count) * static_cast<double>(min_bytes) > static_cast<double>(bytes.size() - pos)) {
      throw InputError(where, "element '" + e.name + "' claims " + std::to_string(e.count) + " entries, more than the file holds");
    }
  }
  std::istringstream text(ascii ? bytes.substr(pos) : std::string());
  auto scalar = [&](const std::string& type) -> double {
    if (ascii) {
      double v = 0.0;
      if (!(text >> v)) throw InputError(where, "truncated or malformed data");
      return v;
    }
    const int size = type_size(type);
    if (size == 0) throw InputError(where, "unknown PLY type '" + type + "'");
    if (pos + static_cast<std::size_t>(size) > bytes.size()) throw InputError(where, "truncated data");
    const double v = read_scalar(bytes.data() + pos, type);
    pos += static_cast<std::size_t>(size);
    return v;
  };
  TriMesh mesh;
  fields = {};
  std::vector<std::vector<std::int32_t>> faces;
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      if (mesh.vertices.rows() > 0) throw InputError(where, "more than one vertex element");
      int xyz = 0;
      for (const auto& [type, name] : e.props) {
        if (type.rfind("list", 0) == 0) throw InputError(where, "list property on vertices");
        if (name != "x" && name != "y" && name != "z") fields.names.push_back(name);
        else ++xyz;
      }
      if (xyz != 3) throw InputError(where, "vertices need x, y and z properties");
      mesh.vertices = Vertices::Zero(e.count, 3);
      fields.values.resize(e.count, static_cast<Eigen::Index>(fields.names.size()));
      for (long long i = 0; i < e.count; ++i) {
        Eigen::Index c = 0;
        for (const auto& [type, name] : e.props) {
          const double v = scalar(type);
          if (name == "x") mesh.vertices(i, 0) = v;
          else if (name == "y") mesh.vertices(i, 1) = v;
          else if (name == "z") mesh.vertices(i, 2) = v;
          else fields.values(i, c++) = v;
        }
      }
    } else {
      for (long long i = 0; i < e.count; ++i) {
        for (const auto& [type, name] : e.props) {
          if (type.rfind("list:", 0) == 0) {
            const std::string rest = type.substr(5);
            const std::string count_type = rest.substr(0, rest.find(':')), index_type = rest.substr(rest.find(':') + 1);
            const double n = scalar(count_type);
            if (!(n >= 0.0 && n <= 1e6)) throw InputError(where, "bad list length");
            std::vector<double> values(static_cast<std::size_t>(n));
            for (auto& k : values) k = scalar(index_type);
            if (e.name == "face" && (name == "vertex_indices" || name == "vertex_index")) {
              std::vector<std::int32_t> idx;
              for (const double k : values) {
                if (!(k >= 0.0 && k < static_cast<double>(mesh.num_vertices())) || k != std::floor(k)) {
                  throw InputError(where, "face " + std::to_string(i) + ": vertex index out of range");
                }
                idx.push_back(static_cast<std::int32_t>(k));
              }
              if (idx.size() != 3) throw InputError(where, "face " + std::to_string(i) + " is not a triangle");
              faces.push_back(std::move(idx));
            }
          } else {
            (void)scalar(type);
          }
        }
      }
    }
  }
  mesh.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t v = faces[f][static_cast<std::size_t>(k)];
      if (v < 0 || v >= mesh.num_vertices()) throw InputError(where, "face " + std::to_string(f) + ": vertex index out of range");
      mesh.faces(static_cast<Eigen::Index>(f), k) = v;
    }
  }
  if (!mesh.vertices.allFinite()) throw InputError(where, "non-finite vertex coordinates");
  return mesh;
}

}  // namespace hopnav::mesh
