#pragma once
// Private: one PLY header parser and body walker for every PLY hopnav reads — the check that a
// shape file's body matches its header before assimp or PCL see it (Debian's assimp aborts on a
// cut file), the point-cloud test, and the field-PLY reader. Written by hand because assimp and
// PCL expose no validation step and crash on what this rejects.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace hopnav::mesh::detail {

enum class PlyType : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

/// Bytes of one value of `t` in a binary body.
int ply_type_size(PlyType t);

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;  ///< the value type (of the entries, for a list)
  bool list = false;
  PlyType count_type = PlyType::uint8;  ///< lists only
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  /// Index of the property called `name`, or -1.
  [[nodiscard]] int find(std::string_view name) const;
};

struct PlyHeader {
  enum class Encoding { ascii, binary_little_endian, binary_big_endian };
  Encoding encoding = Encoding::ascii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;  ///< first byte after "end_header" and its line end
  /// Index of the element called `name`, or -1.
  [[nodiscard]] int find(std::string_view name) const;
};

/// Parses the header of the PLY file in `bytes`. Throws InputError naming `file` for anything
/// that is not a well-formed PLY header: no "ply" magic, no end_header within 1 MiB, an unknown
/// line, format or type, a property outside an element, a count that is not a whole number.
PlyHeader parse_ply_header(std::string_view bytes, const std::string& file);

/// One value of the body: element `element`, row `row`, property `property`. A list is reported
/// as its length first (`is_count`, `value` = `entries`), then its entries (`entry` = position).
struct PlyValue {
  int element = 0;
  std::uint64_t row = 0;
  int property = 0;
  bool is_count = false;
  std::uint32_t entry = 0;
  std::uint32_t entries = 0;
  double value = 0.0;
};

/// Walks the whole body in file order, calling `visit` for every value, and checks that it is
/// there and well formed: every row of every element present (ASCII: one row per line, exactly
/// its number of numeric tokens; binary: enough bytes), integers whole and within their type,
/// list lengths not negative and at most `max_list` entries. Bytes after the last row are
/// ignored, as assimp and PCL do. Throws InputError naming `file` and the first problem
/// ("truncated: the header declares 49152 face rows, the file ends in row 31337").
void walk_ply_body(std::string_view bytes, const PlyHeader& header, const std::string& file,
                   const std::function<void(const PlyValue&)>& visit, std::uint32_t max_list = 1u << 16);

/// The checks hopnav makes before handing a PLY shape to assimp or PCL: a vertex element with
/// scalar x, y, z; a face element with a vertex_indices (or vertex_index) list whose every face
/// has 3 to 65536 corners, each a valid vertex index; every other element's body well formed; and
/// the memory that importing it would take within the input memory limit. A header without faces
/// passes (the caller decides whether points are welcome). Throws InputError naming `file`.
void check_ply_mesh(std::string_view bytes, const PlyHeader& header, const std::string& file);

/// True when the header declares no faces (no face element, or zero of them): a point cloud.
bool ply_is_point_cloud(const PlyHeader& header);

}  // namespace hopnav::mesh::detail
