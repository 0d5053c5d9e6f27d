// Binary PLY with named per-vertex scalar fields (save_ply_with_fields / load_ply_with_fields).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/limits.hpp"
#include "hopnav/mesh/textured_export.hpp"
#include "ply_format.hpp"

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
  core::write_file_atomically(path, out);
}

TriMesh load_ply_with_fields(const std::filesystem::path& path, VertexFieldTable& fields) {
  const std::string bytes = core::read_file(path);
  const std::string where = path.string();
  const detail::PlyHeader header = detail::parse_ply_header(bytes, where);
  const int vi = header.find("vertex");
  if (vi < 0) throw InputError(where, "the PLY has no vertex element");
  const detail::PlyElement& vertex = header.elements[static_cast<std::size_t>(vi)];
  // Column of each vertex property: 0-2 for x, y, z, 3 + k for the k-th field.
  std::vector<int> column;
  fields = {};
  int xyz = 0;
  for (const detail::PlyProperty& p : vertex.properties) {
    if (p.list) throw InputError(where, "list property on vertices");
    if (p.name == "x" || p.name == "y" || p.name == "z") {
      column.push_back(p.name[0] - 'x');
      ++xyz;
    } else {
      column.push_back(3 + static_cast<int>(fields.names.size()));
      fields.names.push_back(p.name);
    }
  }
  if (xyz != 3) throw InputError(where, "vertices need x, y and z properties");
  const int fi = header.find("face");
  int corners = -1;
  std::uint64_t face_count = 0;
  if (fi >= 0) {
    const detail::PlyElement& face = header.elements[static_cast<std::size_t>(fi)];
    corners = face.find("vertex_indices");
    if (corners < 0) corners = face.find("vertex_index");
    if (corners >= 0 && !face.properties[static_cast<std::size_t>(corners)].list) corners = -1;
    if (corners >= 0) face_count = face.count;
  }
  // The body is walked once to check it against the header before anything is sized by it.
  detail::walk_ply_body(bytes, header, where, [](const detail::PlyValue&) {});
  core::check_input_allocation(where, core::saturating_mul(vertex.count, 8 * (3 + fields.names.size())) + core::saturating_mul(face_count, 12),
                         "the PLY's " + std::to_string(vertex.count) + " vertices and " + std::to_string(face_count) + " faces");
  TriMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(vertex.count), 3);
  fields.values.resize(static_cast<Eigen::Index>(vertex.count), static_cast<Eigen::Index>(fields.names.size()));
  mesh.faces.resize(static_cast<Eigen::Index>(face_count), 3);
  detail::walk_ply_body(bytes, header, where, [&](const detail::PlyValue& v) {
    if (v.element == vi) {
      const auto i = static_cast<Eigen::Index>(v.row);
      const int c = column[static_cast<std::size_t>(v.property)];
      if (c < 3) mesh.vertices(i, c) = v.value;
      else fields.values(i, c - 3) = v.value;
    } else if (v.element == fi && v.property == corners) {
      if (v.is_count) {
        if (v.entries != 3) throw InputError(where, "face " + std::to_string(v.row) + " is not a triangle");
        return;
      }
      if (!(v.value >= 0.0 && v.value < static_cast<double>(vertex.count)) || v.value != std::floor(v.value)) {
        throw InputError(where, "face " + std::to_string(v.row) + ": vertex index out of range");
      }
      mesh.faces(static_cast<Eigen::Index>(v.row), static_cast<Eigen::Index>(v.entry)) = static_cast<std::int32_t>(v.value);
    }
  });
  if (!mesh.vertices.allFinite()) throw InputError(where, "non-finite vertex coordinates");
  return mesh;
}

}  // namespace hopnav::mesh
