#include "ply_format.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "hopnav/core/error.hpp"
#include "hopnav/core/limits.hpp"
#include "text_lines.hpp"

namespace hopnav::mesh::detail {

namespace {

constexpr std::size_t kMaxHeaderBytes = 1u << 20;

bool type_from_name(std::string_view t, PlyType& out) {
  struct Name {
    std::string_view name;
    PlyType type;
  };
  static constexpr Name names[] = {
      {"char", PlyType::int8},     {"int8", PlyType::int8},       {"uchar", PlyType::uint8},   {"uint8", PlyType::uint8},
      {"short", PlyType::int16},   {"int16", PlyType::int16},     {"ushort", PlyType::uint16}, {"uint16", PlyType::uint16},
      {"int", PlyType::int32},     {"int32", PlyType::int32},     {"uint", PlyType::uint32},   {"uint32", PlyType::uint32},
      {"float", PlyType::float32}, {"float32", PlyType::float32}, {"double", PlyType::float64}, {"float64", PlyType::float64}};
  for (const Name& n : names) {
    if (n.name == t) {
      out = n.type;
      return true;
    }
  }
  return false;
}

bool is_integer(PlyType t) { return t != PlyType::float32 && t != PlyType::float64; }

/// Smallest and largest value of an integer type.
std::pair<double, double> integer_range(PlyType t) {
  switch (t) {
    case PlyType::int8: return {-128.0, 127.0};
    case PlyType::uint8: return {0.0, 255.0};
    case PlyType::int16: return {-32768.0, 32767.0};
    case PlyType::uint16: return {0.0, 65535.0};
    case PlyType::int32: return {-2147483648.0, 2147483647.0};
    case PlyType::uint32: return {0.0, 4294967295.0};
    default: return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  }
}

/// Reads one binary value of type `t` at `p` (host is little-endian; `swap` for big-endian data).
double binary_value(const char* p, PlyType t, bool swap) {
  unsigned char b[8];
  const int n = ply_type_size(t);
  std::memcpy(b, p, static_cast<std::size_t>(n));
  if (swap) std::reverse(b, b + n);
  auto as = [&b]<typename T>(T) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return static_cast<double>(v);
  };
  switch (t) {
    case PlyType::int8: return as(std::int8_t{});
    case PlyType::uint8: return as(std::uint8_t{});
    case PlyType::int16: return as(std::int16_t{});
    case PlyType::uint16: return as(std::uint16_t{});
    case PlyType::int32: return as(std::int32_t{});
    case PlyType::uint32: return as(std::uint32_t{});
    case PlyType::float32: return as(float{});
    case PlyType::float64: return as(double{});
  }
  return 0.0;
}

static_assert(std::endian::native == std::endian::little, "the PLY reader assumes a little-endian host");

}  // namespace

int ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::int8:
    case PlyType::uint8: return 1;
    case PlyType::int16:
    case PlyType::uint16: return 2;
    case PlyType::int32:
    case PlyType::uint32:
    case PlyType::float32: return 4;
    case PlyType::float64: return 8;
  }
  return 0;
}

int PlyElement::find(std::string_view n) const {
  for (std::size_t i = 0; i < properties.size(); ++i) {
    if (properties[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

int PlyHeader::find(std::string_view n) const {
  for (std::size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

PlyHeader parse_ply_header(std::string_view bytes, const std::string& file) {
  auto fail = [&](const std::string& what) { throw InputError(file, what); };
  if (bytes.substr(0, 3) != "ply" || bytes.size() < 4 || (bytes[3] != '\n' && bytes[3] != '\r')) {
    fail("not a PLY file (it does not start with 'ply')");
  }
  const std::size_t header_end = std::min(bytes.find("end_header"), bytes.size());
  if (const std::size_t at = find_control_character(bytes.substr(0, header_end)); at != std::string_view::npos) {
    fail("PLY header: control character at byte " + std::to_string(at));
  }
  for (std::size_t i = 0; i < header_end; ++i) {
    if (static_cast<unsigned char>(bytes[i]) > 126) fail("PLY header: a byte that is not ASCII at byte " + std::to_string(i));
  }
  // Element and property names are identifiers: assimp and PCL recognize elements by prefix and
  // would read other names differently from this check.
  auto identifier = [](std::string_view n) {
    if (n.empty() || std::isdigit(static_cast<unsigned char>(n[0]))) return false;
    return std::all_of(n.begin(), n.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
  };
  PlyHeader h;
  bool format_seen = false;
  std::size_t line_number = 0;
  std::size_t pos = 0;
  std::vector<std::string_view> tokens;
  while (true) {
    if (pos >= bytes.size() || pos > kMaxHeaderBytes) fail("PLY header without end_header (cut short, or not a PLY file)");
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) fail("PLY header without end_header (cut short)");
    std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    split_words(line, tokens);
    ++line_number;
    // "ply" first and only there, "format" next, no blank lines: PCL's and assimp's header
    // parsers differ on anything looser.
    if (tokens.empty()) fail("PLY header: blank line " + std::to_string(line_number));
    const std::string_view key = tokens[0];
    if (line_number == 1) {
      if (key != "ply" || tokens.size() != 1) fail("not a PLY file (it does not start with a 'ply' line)");
      continue;
    }
    if (line_number == 2 && key != "format") fail("PLY header: the format line must follow 'ply'");
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      if (tokens.size() != 1) fail("PLY header: text after end_header");
      break;
    }
    if (key == "format") {
      if (tokens.size() != 3) fail("PLY header: bad format line '" + printable(line) + "'");
      if (tokens[1] == "ascii") h.encoding = PlyHeader::Encoding::ascii;
      else if (tokens[1] == "binary_little_endian") h.encoding = PlyHeader::Encoding::binary_little_endian;
      else if (tokens[1] == "binary_big_endian") h.encoding = PlyHeader::Encoding::binary_big_endian;
      else fail("PLY header: unknown format '" + printable(tokens[1]) + "'");
      if (tokens[2] != "1.0" && tokens[2] != "1") fail("PLY header: unsupported version '" + printable(tokens[2]) + "'");
      if (format_seen) fail("PLY header: a second format line");
      format_seen = true;
    } else if (key == "element") {
      if (tokens.size() != 3) fail("PLY header: bad element line '" + printable(line) + "'");
      PlyElement e;
      e.name = std::string(tokens[1]);
      if (!identifier(e.name)) fail("PLY header: element name '" + printable(e.name) + "' is not an identifier");
      const auto [ptr, ec] = std::from_chars(tokens[2].data(), tokens[2].data() + tokens[2].size(), e.count);
      if (ec != std::errc() || ptr != tokens[2].data() + tokens[2].size()) {
        fail("PLY header: element '" + printable(tokens[1]) + "' has a bad count '" + printable(tokens[2]) + "'");
      }
      if (h.find(e.name) >= 0) fail("PLY header: element '" + printable(e.name) + "' declared twice");
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) fail("PLY header: property before any element");
      PlyProperty p;
      if (tokens.size() == 5 && tokens[1] == "list") {
        p.list = true;
        if (!type_from_name(tokens[2], p.count_type) || !is_integer(p.count_type)) fail("PLY header: bad list count type '" + printable(tokens[2]) + "'");
        if (!type_from_name(tokens[3], p.type)) fail("PLY header: unknown type '" + printable(tokens[3]) + "'");
        p.name = std::string(tokens[4]);
      } else if (tokens.size() == 3) {
        if (!type_from_name(tokens[1], p.type)) fail("PLY header: unknown type '" + printable(tokens[1]) + "'");
        p.name = std::string(tokens[2]);
      } else {
        fail("PLY header: bad property line '" + printable(line) + "'");
      }
      if (!identifier(p.name)) fail("PLY header: property name '" + printable(p.name) + "' is not an identifier");
      PlyElement& e = h.elements.back();
      if (e.find(p.name) >= 0) fail("PLY header: property '" + printable(p.name) + "' of '" + printable(e.name) + "' declared twice");
      e.properties.push_back(std::move(p));
    } else {
      fail("PLY header: unknown line '" + printable(line) + "'");
    }
  }
  if (!format_seen) fail("PLY header has no format line");
  for (const PlyElement& e : h.elements) {
    if (e.count > 0 && e.properties.empty()) fail("PLY header: element '" + printable(e.name) + "' has rows but no properties");
  }
  h.body_offset = pos;
  return h;
}

void walk_ply_body(std::string_view bytes, const PlyHeader& header, const std::string& file,
                   const std::function<void(const PlyValue&)>& visit, std::uint32_t max_list) {
  auto fail = [&](const std::string& what) { throw InputError(file, what); };
  std::size_t pos = header.body_offset;
  PlyValue v;
  // One row of element `e`: every property in order, a list as its length, then its entries;
  // `read(type)` gives the next value, `where()` the row for messages.
  auto visit_row = [&](const PlyElement& e, auto&& read, auto&& where) {
    for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
      const PlyProperty& p = e.properties[pi];
      v.property = static_cast<int>(pi);
      v.entry = 0;
      if (!p.list) {
        v.entries = 0;
        v.value = read(p.type);
        visit(v);
        continue;
      }
      const double n = read(p.count_type);
      if (n < 0.0 || n > static_cast<double>(max_list)) fail(where() + "list length " + std::to_string(static_cast<long long>(n)) + " out of range");
      v.entries = static_cast<std::uint32_t>(n);
      v.is_count = true;
      v.value = n;
      visit(v);
      v.is_count = false;
      for (std::uint32_t k = 0; k < v.entries; ++k) {
        v.entry = k;
        v.value = read(p.type);
        visit(v);
      }
    }
  };
  if (header.encoding == PlyHeader::Encoding::ascii) {
    if (const std::size_t at = find_control_character(bytes.substr(std::min(pos, bytes.size()))); at != std::string_view::npos) {
      fail("control character at byte " + std::to_string(pos + at) + " of an ASCII PLY body");
    }
    std::vector<std::string_view> tokens;
    Lines lines(bytes, pos, static_cast<std::size_t>(std::count(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(pos), '\n')));
    std::string_view line;
    for (std::size_t ei = 0; ei < header.elements.size(); ++ei) {
      const PlyElement& e = header.elements[ei];
      v.element = static_cast<int>(ei);
      for (std::uint64_t row = 0; row < e.count; ++row) {
        do {  // the next line with values
          if (!lines.next(line)) {
            fail("truncated: the header declares " + std::to_string(e.count) + " " + printable(e.name) + " rows, the file ends in row " +
                 std::to_string(row));
          }
          split_words(line, tokens);
        } while (tokens.empty());
        const std::size_t line_number = lines.number();
        v.row = row;
        std::size_t t = 0;
        auto where = [&] { return "line " + std::to_string(line_number) + " (" + printable(e.name) + " " + std::to_string(row) + "): "; };
        auto number = [&](PlyType type) {
          if (t >= tokens.size()) fail(where() + "too few values (cut short?)");
          const std::string_view s = tokens[t++];
          double x = 0.0;
          if (is_integer(type)) {
            // assimp reads unsigned values without a sign: "+3" would be 0 there.
            std::int64_t i = 0;
            if (s.front() == '+' || !parse_integer(s, i)) fail(where() + "not an integer: '" + printable(s) + "'");
            x = static_cast<double>(i);
            const auto [lo, hi] = integer_range(type);
            if (x < lo || x > hi) fail(where() + "integer out of its type's range: '" + printable(s) + "'");
          } else if (!parse_number(s, x)) {
            fail(where() + "not a number: '" + printable(s) + "'");
          }
          return x;
        };
        visit_row(e, number, where);
        if (t != tokens.size()) fail(where() + "more values than the header declares");
      }
    }
    return;
  }
  const bool swap = header.encoding == PlyHeader::Encoding::binary_big_endian;
  for (std::size_t ei = 0; ei < header.elements.size(); ++ei) {
    const PlyElement& e = header.elements[ei];
    v.element = static_cast<int>(ei);
    // Fixed-size rows can be checked against the file size at once, before any is read.
    bool fixed = true;
    std::uint64_t row_bytes = 0;
    for (const PlyProperty& p : e.properties) {
      fixed &= !p.list;
      row_bytes += static_cast<std::uint64_t>(p.list ? ply_type_size(p.count_type) : ply_type_size(p.type));
    }
    const std::uint64_t left = bytes.size() - std::min(pos, bytes.size());
    if (e.count > 0 && (fixed ? core::saturating_mul(e.count, row_bytes) > left : e.count > left / std::max<std::uint64_t>(row_bytes, 1))) {
      fail("truncated: the header declares " + std::to_string(e.count) + " " + printable(e.name) + " rows, more than the " +
           std::to_string(left) + " bytes left hold");
    }
    for (std::uint64_t row = 0; row < e.count; ++row) {
      v.row = row;
      auto take = [&](PlyType type) {
        const auto n = static_cast<std::size_t>(ply_type_size(type));
        if (pos + n > bytes.size()) {
          fail("truncated: the header declares " + std::to_string(e.count) + " " + printable(e.name) + " rows, the file ends in row " +
               std::to_string(row));
        }
        const double x = binary_value(bytes.data() + pos, type, swap);
        pos += n;
        return x;
      };
      visit_row(e, take, [&] { return printable(e.name) + " " + std::to_string(row) + ": "; });
    }
  }
}

bool ply_is_point_cloud(const PlyHeader& header) {
  const int f = header.find("face");
  return f < 0 || header.elements[static_cast<std::size_t>(f)].count == 0;
}

void check_ply_mesh(std::string_view bytes, const PlyHeader& header, const std::string& file) {
  auto fail = [&](const std::string& what) { throw InputError(file, what); };
  const int vi = header.find("vertex");
  if (vi < 0) fail("PLY header declares no vertex element");
  const PlyElement& vertex = header.elements[static_cast<std::size_t>(vi)];
  for (const char* axis : {"x", "y", "z"}) {
    const int p = vertex.find(axis);
    if (p < 0 || vertex.properties[static_cast<std::size_t>(p)].list) fail(std::string("PLY vertices have no scalar '") + axis + "' property");
  }
  const int fi = header.find("face");
  int corners = -1;
  if (fi >= 0) {
    const PlyElement& face = header.elements[static_cast<std::size_t>(fi)];
    corners = face.find("vertex_indices");
    if (corners < 0) corners = face.find("vertex_index");
    if (face.count > 0 && (corners < 0 || !face.properties[static_cast<std::size_t>(corners)].list)) {
      fail("PLY faces have no vertex_indices list");
    }
  }
  const double vertices = static_cast<double>(vertex.count);
  walk_ply_body(bytes, header, file, [&](const PlyValue& v) {
    if (v.element != fi || v.property != corners) return;
    if (v.is_count) {
      if (v.entries < 3) fail("face " + std::to_string(v.row) + " has " + std::to_string(v.entries) + " corners (a face needs at least 3)");
      return;
    }
    if (!(v.value >= 0.0 && v.value < vertices) || v.value != std::floor(v.value)) {
      fail("face " + std::to_string(v.row) + ": vertex index " + std::to_string(static_cast<long long>(v.value)) + " out of range (" +
           std::to_string(vertex.count) + " vertices)");
    }
  });
  // What assimp's PLY importer holds per row and per value (its DOM keeps every value), measured
  // loosely; the estimate only has to keep a hostile header from reaching a huge allocation.
  std::uint64_t rows = 0, values = 0;
  for (const PlyElement& e : header.elements) {
    rows += e.count;
    values = std::min<std::uint64_t>(UINT64_MAX / 2, values + core::saturating_mul(e.count, e.properties.size()));
  }
  core::check_input_allocation(file, std::min<std::uint64_t>(UINT64_MAX / 2, core::saturating_mul(rows, 128)) + core::saturating_mul(values, 32),
                         "importing the PLY's " + std::to_string(rows) + " rows");
}

}  // namespace hopnav::mesh::detail
