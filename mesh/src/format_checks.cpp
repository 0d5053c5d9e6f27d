#include "format_checks.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "hopnav/core/error.hpp"
#include "hopnav/core/limits.hpp"
#include "ply_format.hpp"
#include "text_lines.hpp"

namespace hopnav::mesh::detail {

namespace {

constexpr std::array<const char*, 6> kAssimpFormats = {"obj", "ply", "stl", "off", "gltf", "glb"};

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

std::string hex_byte(char c) {
  static const char* digits = "0123456789abcdef";
  const auto u = static_cast<unsigned char>(c);
  return {digits[u >> 4], digits[u & 15]};
}

std::uint32_t read_u32(std::string_view b, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

/// Throws unless `bytes` is free of control characters (text_lines.hpp: find_control_character).
void check_plain_text(std::string_view bytes, const std::string& file, const std::string& format) {
  if (const std::size_t at = find_control_character(bytes); at != std::string_view::npos) {
    throw InputError(file, "control character 0x" + hex_byte(bytes[at]) + " at byte " + std::to_string(at) + " of a text " + format +
                               " file (a binary file under a text format's name?)");
  }
}

// ---- STL -------------------------------------------------------------------------------------

void check_stl(std::string_view bytes, const std::string& file) {
  auto fail = [&](const std::string& what) { throw InputError(file, what); };
  // assimp's rule: binary when the size is exactly 84 + 50 n for the n at byte 80.
  if (bytes.size() >= 84) {
    const std::uint64_t n = read_u32(bytes, 80);
    if (84 + 50 * n == bytes.size()) {
      if (n == 0) fail("binary STL with no triangles");
      core::check_input_allocation(file, core::saturating_mul(n, 160), "importing the STL's " + std::to_string(n) + " triangles");
      return;
    }
  }
  std::size_t first = 0;
  while (first < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[first]))) ++first;
  if (!(bytes.size() - first >= 5 && iequals(bytes.substr(first, 5), "solid"))) {
    if (bytes.size() < 84) fail("too short for a binary STL (" + std::to_string(bytes.size()) + " bytes) and not an ASCII one");
    const std::uint64_t n = read_u32(bytes, 80);
    fail("truncated or padded binary STL: its header declares " + std::to_string(n) + " triangles (" + std::to_string(84 + 50 * n) +
         " bytes), the file has " + std::to_string(bytes.size()));
  }
  // ASCII: solid NAME { facet normal a b c / outer loop / vertex x y z (3) / endloop / endfacet }
  // endsolid NAME, possibly several solids.
  check_plain_text(bytes, file, "STL");
  enum class State { outside, solid, facet, loop, end_loop, end_facet };
  State state = State::outside;
  int vertices = 0;
  std::uint64_t facets = 0;
  Lines lines(bytes);
  std::string_view line;
  std::vector<std::string_view> w;
  auto numbers = [&](std::size_t from, std::size_t count) {
    double x = 0.0;
    if (w.size() != from + count) fail("line " + std::to_string(lines.number()) + ": expected " + std::to_string(count) + " numbers");
    for (std::size_t i = from; i < w.size(); ++i) {
      if (!parse_number(w[i], x)) fail("line " + std::to_string(lines.number()) + ": not a number: '" + printable(w[i]) + "'");
    }
  };
  while (lines.next(line)) {
    split_words(line, w);
    if (w.empty()) continue;
    const std::string_view k = w[0];
    auto unexpected = [&] { fail("line " + std::to_string(lines.number()) + ": unexpected '" + printable(k) + "' in an ASCII STL"); };
    switch (state) {
      case State::outside:
        if (!iequals(k, "solid")) unexpected();
        state = State::solid;
        break;
      case State::solid:
        if (iequals(k, "endsolid")) {
          state = State::outside;
        } else if (iequals(k, "facet") && w.size() >= 2 && iequals(w[1], "normal")) {
          numbers(2, 3);
          state = State::facet;
        } else {
          unexpected();
        }
        break;
      case State::facet:
        if (!(iequals(k, "outer") && w.size() == 2 && iequals(w[1], "loop"))) unexpected();
        state = State::loop;
        vertices = 0;
        break;
      case State::loop:
        if (iequals(k, "vertex")) {
          numbers(1, 3);
          if (++vertices == 3) state = State::end_loop;
        } else {
          unexpected();
        }
        break;
      case State::end_loop:
        if (!iequals(k, "endloop")) fail("line " + std::to_string(lines.number()) + ": a facet needs exactly 3 vertices, then endloop");
        state = State::end_facet;
        break;
      case State::end_facet:
        if (!iequals(k, "endfacet")) unexpected();
        ++facets;
        state = State::solid;
        break;
    }
  }
  if (state != State::outside) fail("truncated ASCII STL: it ends inside a " + std::string(state == State::solid ? "solid" : "facet") + " (no endsolid)");
  if (facets == 0) fail("ASCII STL with no facets");
  core::check_input_allocation(file, core::saturating_mul(facets, 200), "importing the STL's " + std::to_string(facets) + " facets");
}

// ---- OFF -------------------------------------------------------------------------------------

void check_off(std::string_view bytes, const std::string& file) {
  auto fail = [&](std::size_t line, const std::string& what) {
    throw InputError(file, (line ? "line " + std::to_string(line) + ": " : std::string()) + what);
  };
  Lines lines(bytes);
  std::string_view line;
  std::vector<std::string_view> w;
  // The next line with words, '#' comments removed.
  auto next = [&]() {
    while (lines.next(line)) {
      if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
      split_words(line, w);
      if (!w.empty()) return true;
    }
    return false;
  };
  if (!next()) fail(0, "empty OFF file");
  // [ST][C][N]OFF; the 4- and n-dimensional variants and binary OFF are not supported.
  std::string_view key = w[0];
  for (const char* prefix : {"ST", "C", "N"}) {
    if (key.substr(0, std::strlen(prefix)) == prefix) key.remove_prefix(std::strlen(prefix));
  }
  if (key != "OFF") fail(lines.number(), "not an OFF file (expected OFF, COFF, NOFF, STOFF...; 4OFF, nOFF are not supported)");
  if (w.size() > 1 && w[1] == "BINARY") fail(lines.number(), "binary OFF is not supported");
  std::size_t at = 1;  // the counts follow OFF on its line, or on the next
  if (w.size() == 1) {
    if (!next()) fail(0, "OFF file without its vertex and face counts");
    at = 0;
  }
  std::int64_t nv = -1, nf = -1, ne = 0;
  if (w.size() < at + 2 || !parse_integer(w[at], nv) || !parse_integer(w[at + 1], nf) || (w.size() > at + 2 && !parse_integer(w[at + 2], ne)) ||
      nv < 0 || nf < 0 || ne < 0) {
    fail(lines.number(), "expected the counts 'vertices faces edges'");
  }
  // Every row needs a line: a count beyond the lines the file holds is refused before anything
  // is allocated for it.
  const auto lines_in_file = static_cast<std::int64_t>(std::count(bytes.begin(), bytes.end(), '\n')) + 1;
  if (nv > lines_in_file || nf > lines_in_file || nv + nf > lines_in_file) {
    fail(0, "truncated: the header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces, the file has " +
                std::to_string(lines_in_file) + " lines");
  }
  double x = 0.0;
  for (std::int64_t i = 0; i < nv; ++i) {
    if (!next()) fail(0, "truncated: the header declares " + std::to_string(nv) + " vertices, the file ends at vertex " + std::to_string(i));
    if (w.size() < 3) fail(lines.number(), "a vertex needs x y z");
    for (const std::string_view t : w) {
      if (!parse_number(t, x)) fail(lines.number(), "not a number: '" + printable(t) + "'");
    }
  }
  std::uint64_t corners = 0;
  for (std::int64_t f = 0; f < nf; ++f) {
    if (!next()) fail(0, "truncated: the header declares " + std::to_string(nf) + " faces, the file ends at face " + std::to_string(f));
    std::int64_t k = 0;
    if (!parse_integer(w[0], k) || k < 3 || static_cast<std::size_t>(k) + 1 > w.size()) {
      fail(lines.number(), "a face is 'n i1 ... in' with n >= 3 indices");
    }
    for (std::size_t i = 1; i <= static_cast<std::size_t>(k); ++i) {
      std::int64_t v = 0;
      if (!parse_integer(w[i], v) || v < 0 || v >= nv) fail(lines.number(), "vertex index '" + printable(w[i]) + "' out of range");
    }
    for (std::size_t i = static_cast<std::size_t>(k) + 1; i < w.size(); ++i) {
      if (!parse_number(w[i], x)) fail(lines.number(), "not a number: '" + printable(w[i]) + "'");
    }
    corners += static_cast<std::uint64_t>(k);
  }
  core::check_input_allocation(file, core::saturating_mul(static_cast<std::uint64_t>(nv), 64) + core::saturating_mul(corners, 48),
                         "importing the OFF's " + std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces");
}

// ---- OBJ -------------------------------------------------------------------------------------

void check_obj(std::string_view bytes, const std::string& file) {
  auto fail = [&](std::size_t line, const std::string& what) { throw InputError(file, "line " + std::to_string(line) + ": " + what); };
  // Pass 1: how many of each are declared (a face may refer to a vertex declared after it).
  std::array<std::int64_t, 3> total{0, 0, 0};  // v, vt, vn
  {
    Lines lines(bytes);
    std::string_view line;
    std::vector<std::string_view> w;
    while (lines.next(line)) {
      split_words(line, w);
      if (w.empty()) continue;
      if (w[0] == "v") ++total[0];
      else if (w[0] == "vt") ++total[1];
      else if (w[0] == "vn") ++total[2];
    }
  }
  std::array<std::int64_t, 3> seen{0, 0, 0};
  std::uint64_t corners = 0;
  Lines lines(bytes);
  std::string_view line;
  std::vector<std::string_view> w;
  double x = 0.0;
  while (lines.next(line)) {
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    split_words(line, w);
    if (w.empty()) continue;
    const std::string_view k = w[0];
    const std::size_t n = lines.number();
    if (k == "v" || k == "vt" || k == "vn" || k == "vp") {
      const std::size_t need = k == "v" || k == "vn" ? 3 : 1;
      if (w.size() < need + 1) fail(n, "'" + std::string(k) + "' needs " + std::to_string(need) + " numbers");
      for (std::size_t i = 1; i < w.size(); ++i) {
        if (!parse_number(w[i], x)) fail(n, "not a number: '" + printable(w[i]) + "'");
      }
      if (k == "v") ++seen[0];
      else if (k == "vt") ++seen[1];
      else if (k == "vn") ++seen[2];
    } else if (k == "f" || k == "fo" || k == "l" || k == "p") {
      const std::size_t need = k == "p" ? 1 : (k == "l" ? 2 : 3);
      if (w.size() < need + 1) fail(n, "'" + std::string(k) + "' needs at least " + std::to_string(need) + " vertices");
      for (std::size_t i = 1; i < w.size(); ++i) {
        // i, i/j, i//k or i/j/k; negative indices count back from the last one declared.
        std::string_view ref = w[i];
        for (std::size_t part = 0; part < 3; ++part) {
          const std::size_t slash = ref.find('/');
          const std::string_view s = ref.substr(0, slash);
          if (!(part > 0 && s.empty())) {
            std::int64_t idx = 0;
            if (!parse_integer(s, idx) || idx == 0 || (idx > 0 && idx > total[part]) || (idx < 0 && -idx > seen[part])) {
              fail(n, "'" + printable(w[i]) + "' refers to a " + (part == 0 ? "vertex" : part == 1 ? "texture coordinate" : "normal") +
                          " that does not exist");
            }
          }
          if (slash == std::string_view::npos) break;
          ref.remove_prefix(slash + 1);
          if (part == 2) fail(n, "bad vertex reference '" + printable(w[i]) + "'");
        }
      }
      corners += w.size() - 1;
    } else if (k != "o" && k != "g" && k != "s" && k != "usemtl" && k != "mtllib") {
      fail(n, "'" + printable(k) + "' is not an OBJ keyword hopnav reads (v, vt, vn, vp, f, l, p, o, g, s, usemtl, mtllib)");
    }
  }
  if (seen[0] == 0) fail(lines.number(), "no vertices");
  core::check_input_allocation(file, core::saturating_mul(static_cast<std::uint64_t>(total[0] + total[1] + total[2]), 64) + core::saturating_mul(corners, 64),
                         "importing the OBJ's " + std::to_string(total[0]) + " vertices");
}

// ---- glTF 2.0 --------------------------------------------------------------------------------

using Json = nlohmann::json;

/// Decoded length of a base64 text, or -1 when it is not base64.
std::int64_t base64_length(std::string_view s) {
  std::size_t n = s.size();
  while (n > 0 && s[n - 1] == '=') --n;
  if (s.size() % 4 != 0 || s.size() - n > 2) return -1;
  for (std::size_t i = 0; i < n; ++i) {
    const char c = s[i];
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '+' || c == '/')) return -1;
  }
  return static_cast<std::int64_t>(n * 3 / 4);
}

class GltfCheck {
 public:
  /// `bin`: the .glb's binary chunk (empty for .gltf); `bin_chunk` its length, or -1 without one.
  GltfCheck(const Json& doc, const std::string& file, std::string_view bin, std::int64_t bin_chunk)
      : bin_(bin), doc_(doc), file_(file), bin_chunk_(bin_chunk) {}

  void run() {
    if (!doc_.is_object()) fail("the glTF JSON is not an object");
    const Json* asset = member(doc_, "asset");
    if (!asset || !asset->is_object() || !asset->contains("version") || !(*asset)["version"].is_string() ||
        (*asset)["version"].get<std::string>().rfind("2.", 0) != 0) {
      fail("not glTF 2.0 (asset.version must be \"2.x\"; glTF 1.0 is not supported)");
    }
    if (const Json* used = member(doc_, "extensionsRequired"); used && !(used->is_array() && used->empty())) {
      fail("the glTF requires extensions (extensionsRequired), which hopnav does not read");
    }
    check_buffers();
    check_buffer_views();
    check_accessors();
    check_meshes();
    check_nodes();
    check_references();
    core::check_input_allocation(file_, core::saturating_mul(static_cast<std::uint64_t>(buffer_bytes_), 4) + core::saturating_mul(elements_, 64),
                           "importing the glTF's buffers");
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw InputError(file_, what); }

  static const Json* member(const Json& o, const char* key) {
    if (!o.is_object()) return nullptr;
    const auto it = o.find(key);
    return it == o.end() ? nullptr : &*it;
  }

  /// The array `key` of the document (empty when absent); anything else is refused.
  const Json& array(const char* key) const {
    static const Json empty = Json::array();
    const Json* a = member(doc_, key);
    if (!a) return empty;
    if (!a->is_array()) fail(std::string("glTF '") + key + "' is not an array");
    return *a;
  }

  /// A non-negative integer member; `fallback` when absent and optional.
  std::int64_t integer(const Json& o, const char* key, const std::string& where, std::int64_t fallback = -1) const {
    const Json* v = member(o, key);
    if (!v) {
      if (fallback >= 0) return fallback;
      fail(where + " has no " + key);
    }
    if (!v->is_number_integer() && !v->is_number_unsigned()) fail(where + "." + key + " is not a whole number");
    const auto x = v->get<std::int64_t>();
    if (x < 0 || x > (std::int64_t{1} << 52)) fail(where + "." + key + " is out of range");
    return x;
  }

  /// An index into the top-level array `target`, when `o` has `key`; -1 when it has not.
  std::int64_t reference(const Json& o, const char* key, const char* target, const std::string& where) const {
    if (!member(o, key)) return -1;
    const std::int64_t i = integer(o, key, where);
    if (i >= static_cast<std::int64_t>(array(target).size())) fail(where + "." + key + " refers to " + target + "[" + std::to_string(i) + "], which does not exist");
    return i;
  }

  void check_buffers() {
    const Json& buffers = array("buffers");
    for (std::size_t i = 0; i < buffers.size(); ++i) {
      const std::string where = "buffers[" + std::to_string(i) + "]";
      const Json& b = buffers[i];
      const std::int64_t length = integer(b, "byteLength", where);
      std::int64_t have = -1;
      if (const Json* uri = member(b, "uri")) {
        if (!uri->is_string()) fail(where + ".uri is not a string");
        const std::string u = uri->get<std::string>();
        if (u.rfind("data:", 0) == 0) {
          const std::size_t comma = u.find(',');
          if (comma == std::string::npos || u.substr(0, comma).find(";base64") == std::string::npos) fail(where + ": only base64 data URIs are read");
          have = base64_length(std::string_view(u).substr(comma + 1));
          if (have < 0) fail(where + ": the data URI is not valid base64");
        } else {
          have = side_file_size(u, where);
        }
      } else if (i == 0 && bin_chunk_ >= 0) {
        have = bin_chunk_;
      } else {
        fail(where + " has no uri (and is not the .glb's binary chunk)");
      }
      if (have < length) fail(where + " declares " + std::to_string(length) + " bytes, its data holds " + std::to_string(have));
      buffer_length_.push_back(length);
      buffer_bytes_ += length;
    }
  }

  /// Size of a buffer's side file: a plain relative path inside the glTF's folder.
  std::int64_t side_file_size(const std::string& uri, const std::string& where) const {
    namespace fs = std::filesystem;
    const fs::path rel(uri);
    if (uri.empty() || uri.find(':') != std::string::npos || uri.find('%') != std::string::npos || rel.is_absolute()) {
      fail(where + ".uri '" + printable(uri) + "' must be a plain relative file name");
    }
    for (const auto& part : rel) {
      if (part == "..") fail(where + ".uri '" + printable(uri) + "' leaves the glTF's folder");
    }
    const fs::path full = fs::path(file_).parent_path() / rel;
    std::error_code ec;
    if (!fs::is_regular_file(full, ec)) fail(where + ": its file " + full.string() + " is missing or not a regular file");
    return static_cast<std::int64_t>(fs::file_size(full, ec));
  }

  void check_buffer_views() {
    const Json& views = array("bufferViews");
    for (std::size_t i = 0; i < views.size(); ++i) {
      const std::string where = "bufferViews[" + std::to_string(i) + "]";
      const Json& v = views[i];
      const std::int64_t buffer = reference(v, "buffer", "buffers", where);
      if (buffer < 0) fail(where + " has no buffer");
      const std::int64_t offset = integer(v, "byteOffset", where, 0), length = integer(v, "byteLength", where);
      const std::int64_t stride = integer(v, "byteStride", where, 0);
      if (stride != 0 && (stride < 4 || stride > 252 || stride % 4 != 0)) fail(where + ".byteStride must be 4 to 252, a multiple of 4");
      if (offset + length > buffer_length_[static_cast<std::size_t>(buffer)]) fail(where + " reaches beyond its buffer");
      view_length_.push_back(length);
      view_stride_.push_back(stride);
    }
  }

  void check_accessors() {
    const Json& accessors = array("accessors");
    for (std::size_t i = 0; i < accessors.size(); ++i) {
      const std::string where = "accessors[" + std::to_string(i) + "]";
      const Json& a = accessors[i];
      if (member(a, "sparse")) fail(where + " is sparse, which hopnav does not read");
      const std::int64_t component = integer(a, "componentType", where);
      int size = 0;
      switch (component) {
        case 5120:
        case 5121: size = 1; break;
        case 5122:
        case 5123: size = 2; break;
        case 5125:
        case 5126: size = 4; break;
        default: fail(where + ".componentType " + std::to_string(component) + " is not a glTF 2.0 type");
      }
      const Json* type = member(a, "type");
      if (!type || !type->is_string()) fail(where + " has no type");
      const std::string t = type->get<std::string>();
      int width = 0;
      for (const auto& [name, n] : {std::pair{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT2", 4}, {"MAT3", 9}, {"MAT4", 16}}) {
        if (t == name) width = n;
      }
      if (width == 0) fail(where + ".type '" + printable(t) + "' is not a glTF type");
      const std::int64_t count = integer(a, "count", where);
      if (count < 1) fail(where + ".count must be at least 1");
      const std::int64_t view = reference(a, "bufferView", "bufferViews", where);
      const std::int64_t offset = integer(a, "byteOffset", where, 0);
      const std::int64_t element = static_cast<std::int64_t>(size) * width;
      if (view >= 0) {
        const std::int64_t stride = view_stride_[static_cast<std::size_t>(view)] ? view_stride_[static_cast<std::size_t>(view)] : element;
        if (offset + stride * (count - 1) + element > view_length_[static_cast<std::size_t>(view)]) {
          fail(where + ": " + std::to_string(count) + " elements do not fit its bufferView");
        }
      } else if (offset != 0) {
        fail(where + " has a byteOffset but no bufferView");
      }
      accessor_count_.push_back(count);
      accessor_type_.push_back(t);
      accessor_component_.push_back(component);
      elements_ += static_cast<std::uint64_t>(count) * static_cast<std::uint64_t>(width);
    }
  }

  void check_meshes() {
    const Json& meshes = array("meshes");
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      const std::string where = "meshes[" + std::to_string(i) + "]";
      const Json* primitives = member(meshes[i], "primitives");
      if (!primitives || !primitives->is_array() || primitives->empty()) fail(where + " has no primitives");
      for (std::size_t p = 0; p < primitives->size(); ++p) {
        const std::string pw = where + ".primitives[" + std::to_string(p) + "]";
        const Json& prim = (*primitives)[p];
        if (member(prim, "targets")) fail(pw + " has morph targets, which hopnav does not read");
        const std::int64_t mode = integer(prim, "mode", pw, 4);
        if (mode > 6) fail(pw + ".mode " + std::to_string(mode) + " is not a glTF primitive mode");
        const Json* attributes = member(prim, "attributes");
        if (!attributes || !attributes->is_object()) fail(pw + " has no attributes");
        std::int64_t vertices = -1;
        for (auto it = attributes->begin(); it != attributes->end(); ++it) {
          const std::string aw = pw + ".attributes." + printable(it.key());
          if (!it->is_number_integer() && !it->is_number_unsigned()) fail(aw + " is not an accessor index");
          const auto a = it->get<std::int64_t>();
          if (a < 0 || a >= static_cast<std::int64_t>(accessor_count_.size())) fail(aw + " refers to an accessor that does not exist");
          const std::int64_t n = accessor_count_[static_cast<std::size_t>(a)];
          if (vertices >= 0 && n != vertices) fail(aw + " has " + std::to_string(n) + " elements, the other attributes " + std::to_string(vertices));
          vertices = n;
          if (it.key() == "POSITION" && (accessor_type_[static_cast<std::size_t>(a)] != "VEC3" || accessor_component_[static_cast<std::size_t>(a)] != 5126)) {
            fail(aw + " must be a float VEC3 accessor");
          }
        }
        if (!attributes->contains("POSITION")) fail(pw + " has no POSITION attribute");
        const std::int64_t indices = reference(prim, "indices", "accessors", pw);
        // Enough corners for the mode (assimp sizes its faces as count - 2 for strips and fans:
        // a count below 3 wraps around to 2^32 faces).
        const std::int64_t corners = indices >= 0 ? accessor_count_[static_cast<std::size_t>(indices)] : vertices;
        const std::int64_t least = mode == 0 ? 1 : mode <= 3 ? 2 : 3;
        if (corners < least || (mode == 4 && corners % 3 != 0) || (mode == 1 && corners % 2 != 0)) {
          fail(pw + ": " + std::to_string(corners) + " corners do not make primitives of mode " + std::to_string(mode));
        }
        if (indices >= 0) {
          const auto k = static_cast<std::size_t>(indices);
          if (accessor_type_[k] != "SCALAR" || (accessor_component_[k] != 5121 && accessor_component_[k] != 5123 && accessor_component_[k] != 5125)) {
            fail(pw + ".indices must be an unsigned integer SCALAR accessor");
          }
          check_index_values(indices, vertices, pw);
        }
        reference(prim, "material", "materials", pw);
      }
    }
  }

  /// Every index of accessor `a` below `vertices`, read from the .glb's binary chunk or a data URI
  /// when the bytes are at hand (side files are left to the isolated reader).
  void check_index_values(std::int64_t a, std::int64_t vertices, const std::string& where) {
    const Json& acc = array("accessors")[static_cast<std::size_t>(a)];
    if (!member(acc, "bufferView")) return;
    const Json& view = array("bufferViews")[static_cast<std::size_t>(integer(acc, "bufferView", where))];
    const auto buffer = static_cast<std::size_t>(integer(view, "buffer", where));
    const std::string_view data = buffer_data(buffer);
    if (data.empty()) return;
    const std::int64_t start = integer(view, "byteOffset", where, 0) + integer(acc, "byteOffset", where, 0);
    const std::int64_t component = integer(acc, "componentType", where);
    const std::int64_t size = component == 5121 ? 1 : component == 5123 ? 2 : 4;
    const std::int64_t stride = integer(view, "byteStride", where, 0) ? integer(view, "byteStride", where, 0) : size;
    const std::int64_t count = integer(acc, "count", where);
    for (std::int64_t i = 0; i < count; ++i) {
      const std::size_t at = static_cast<std::size_t>(start + i * stride);
      if (at + static_cast<std::size_t>(size) > data.size()) fail(where + ".indices reach beyond their buffer");
      std::uint32_t v = 0;
      std::memcpy(&v, data.data() + at, static_cast<std::size_t>(size));
      if (static_cast<std::int64_t>(v) >= vertices) fail(where + ": index " + std::to_string(v) + " out of range (" + std::to_string(vertices) + " vertices)");
    }
  }

  /// The bytes of buffer `b` when they are in the document or the .glb (decoded once), else "".
  std::string_view buffer_data(std::size_t b) {
    if (decoded_.size() <= b) decoded_.resize(b + 1);
    if (!decoded_[b].empty()) return decoded_[b];
    const Json& buf = array("buffers")[b];
    if (const Json* uri = member(buf, "uri")) {
      const std::string& u = uri->get_ref<const std::string&>();
      if (u.rfind("data:", 0) != 0) return {};
      const std::string_view text = std::string_view(u).substr(u.find(',') + 1);
      decoded_[b] = decode_base64(text);
      return decoded_[b];
    }
    return bin_;
  }

  static std::string decode_base64(std::string_view s) {
    auto value = [](char c) -> int {
      if (c >= 'A' && c <= 'Z') return c - 'A';
      if (c >= 'a' && c <= 'z') return c - 'a' + 26;
      if (c >= '0' && c <= '9') return c - '0' + 52;
      return c == '+' ? 62 : 63;
    };
    std::string out;
    out.reserve(s.size() * 3 / 4);
    std::uint32_t acc = 0;
    int bits = 0;
    for (const char c : s) {
      if (c == '=') break;
      acc = (acc << 6) | static_cast<std::uint32_t>(value(c));
      bits += 6;
      if (bits >= 8) {
        bits -= 8;
        out.push_back(static_cast<char>((acc >> bits) & 0xff));
      }
    }
    return out;
  }

  /// Nodes form a forest: every child index valid, no node the child of two parents or of
  /// itself (assimp walks the graph recursively: a cycle would never end).
  void check_nodes() {
    const Json& nodes = array("nodes");
    std::vector<int> parent(nodes.size(), -1);
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const std::string where = "nodes[" + std::to_string(i) + "]";
      reference(nodes[i], "mesh", "meshes", where);
      reference(nodes[i], "camera", "cameras", where);
      reference(nodes[i], "skin", "skins", where);
      const Json* children = member(nodes[i], "children");
      if (!children) continue;
      if (!children->is_array()) fail(where + ".children is not an array");
      for (const Json& c : *children) {
        if (!c.is_number_integer() && !c.is_number_unsigned()) fail(where + ".children holds a non-index");
        const auto k = c.get<std::int64_t>();
        if (k < 0 || k >= static_cast<std::int64_t>(nodes.size())) fail(where + ".children refers to a node that does not exist");
        if (parent[static_cast<std::size_t>(k)] >= 0 || k == static_cast<std::int64_t>(i)) fail(where + ": node " + std::to_string(k) + " has two parents or is its own child");
        parent[static_cast<std::size_t>(k)] = static_cast<int>(i);
      }
    }
    // No cycles: walking up from any node must reach a root within nodes.size() steps.
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      std::size_t steps = 0;
      for (int p = parent[i]; p >= 0; p = parent[static_cast<std::size_t>(p)]) {
        if (++steps > nodes.size()) fail("the glTF node graph has a cycle through nodes[" + std::to_string(i) + "]");
      }
    }
    const Json& scenes = array("scenes");
    for (std::size_t s = 0; s < scenes.size(); ++s) {
      const Json* roots = member(scenes[s], "nodes");
      if (!roots) continue;
      if (!roots->is_array()) fail("scenes[" + std::to_string(s) + "].nodes is not an array");
      for (const Json& r : *roots) {
        if ((!r.is_number_integer() && !r.is_number_unsigned()) || r.get<std::int64_t>() < 0 || r.get<std::int64_t>() >= static_cast<std::int64_t>(nodes.size())) {
          fail("scenes[" + std::to_string(s) + "].nodes refers to a node that does not exist");
        }
      }
    }
    if (member(doc_, "scene")) reference(doc_, "scene", "scenes", "the document");
  }

  /// Materials, textures, images and samplers refer only to what exists (assimp reads the
  /// textures of a .glb it imports).
  void check_references() {
    const Json& textures = array("textures");
    for (std::size_t i = 0; i < textures.size(); ++i) {
      const std::string where = "textures[" + std::to_string(i) + "]";
      reference(textures[i], "source", "images", where);
      reference(textures[i], "sampler", "samplers", where);
    }
    const Json& images = array("images");
    for (std::size_t i = 0; i < images.size(); ++i) {
      const std::string where = "images[" + std::to_string(i) + "]";
      reference(images[i], "bufferView", "bufferViews", where);
      if (const Json* uri = member(images[i], "uri"); uri && uri->is_string() && uri->get<std::string>().rfind("data:", 0) != 0) {
        side_file_size(uri->get<std::string>(), where);
      }
    }
    const Json& materials = array("materials");
    for (std::size_t i = 0; i < materials.size(); ++i) {
      const std::string where = "materials[" + std::to_string(i) + "]";
      for (const char* slot : {"normalTexture", "occlusionTexture", "emissiveTexture"}) {
        if (const Json* t = member(materials[i], slot)) reference(*t, "index", "textures", where + "." + slot);
      }
      if (const Json* pbr = member(materials[i], "pbrMetallicRoughness")) {
        for (const char* slot : {"baseColorTexture", "metallicRoughnessTexture"}) {
          if (const Json* t = member(*pbr, slot)) reference(*t, "index", "textures", where + ".pbrMetallicRoughness." + slot);
        }
      }
    }
    for (const char* unsupported : {"animations", "skins"}) {
      if (!array(unsupported).empty()) fail(std::string("the glTF has ") + unsupported + ", which hopnav does not read");
    }
  }

 private:
  std::string_view bin_;
  const Json& doc_;
  const std::string& file_;
  std::int64_t bin_chunk_;
  std::vector<std::int64_t> buffer_length_, view_length_, view_stride_, accessor_count_, accessor_component_;
  std::vector<std::string> accessor_type_;
  std::vector<std::string> decoded_;
  std::int64_t buffer_bytes_ = 0;
  std::uint64_t elements_ = 0;
};

Json parse_json(std::string_view text, const std::string& file) {
  try {
    return Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {
    std::string what = e.what();
    if (const std::size_t at = what.find("] "); at != std::string::npos) what = what.substr(at + 2);
    throw InputError(file, "the glTF JSON does not parse: " + printable(what, 120));
  }
}

void check_gltf(std::string_view bytes, const std::string& file, bool binary) {
  auto fail = [&](const std::string& what) { throw InputError(file, what); };
  std::string_view json = bytes, bin;
  std::int64_t bin_chunk = -1;
  if (binary) {
    // .glb: 12-byte header (magic, version 2, total length), a JSON chunk, an optional BIN chunk.
    if (bytes.size() < 20 || bytes.substr(0, 4) != "glTF") fail("not a binary glTF (.glb) file");
    if (read_u32(bytes, 4) != 2) fail("binary glTF version " + std::to_string(read_u32(bytes, 4)) + " (only 2 is read)");
    if (read_u32(bytes, 8) != bytes.size()) {
      fail("truncated or padded .glb: its header declares " + std::to_string(read_u32(bytes, 8)) + " bytes, the file has " + std::to_string(bytes.size()));
    }
    const std::uint64_t json_length = read_u32(bytes, 12);
    if (bytes.substr(16, 4) != std::string_view("JSON", 4) || 20 + json_length > bytes.size()) fail(".glb: the first chunk is not a complete JSON chunk");
    json = bytes.substr(20, static_cast<std::size_t>(json_length));
    const std::size_t next = 20 + static_cast<std::size_t>(json_length);
    if (next + 8 <= bytes.size()) {
      const std::uint64_t bin_length = read_u32(bytes, next);
      if (bytes.substr(next + 4, 4) != std::string_view("BIN\0", 4) || next + 8 + bin_length > bytes.size()) fail(".glb: the second chunk is not a complete BIN chunk");
      bin = bytes.substr(next + 8, static_cast<std::size_t>(bin_length));
      bin_chunk = static_cast<std::int64_t>(bin_length);
    } else if (next != bytes.size()) {
      fail(".glb: stray bytes after the JSON chunk");
    }
  }
  const Json doc = parse_json(json, file);
  GltfCheck(doc, file, bin, bin_chunk).run();
}

}  // namespace

bool is_assimp_format(const std::string& ext) {
  return std::find_if(kAssimpFormats.begin(), kAssimpFormats.end(), [&](const char* f) { return ext == f; }) != kAssimpFormats.end();
}

const char* assimp_format_list() { return "obj, ply, stl, off, gltf, glb"; }

bool check_before_assimp(const std::string& ext, std::string_view bytes, const std::string& path) {
  if (ext == "obj" || ext == "off") check_plain_text(bytes, path, ext);
  if (ext == "ply") {
    const PlyHeader header = parse_ply_header(bytes, path);
    if (ply_is_point_cloud(header)) {
      throw InputError(path, "declares points but no faces: a point cloud (reconstruct a surface with `hopnav convert`)");
    }
    check_ply_mesh(bytes, header, path);
    const bool binary = header.encoding != PlyHeader::Encoding::ascii && header.body_offset < bytes.size();
    return !(binary && (bytes[header.body_offset] == '\n' || bytes[header.body_offset] == '\r'));
  } else if (ext == "stl") {
    check_stl(bytes, path);
  } else if (ext == "off") {
    check_off(bytes, path);
  } else if (ext == "obj") {
    check_obj(bytes, path);
  } else if (ext == "gltf" || ext == "glb") {
    check_gltf(bytes, path, ext == "glb");
  } else {
    throw InputError(path, "'." + ext + "' is not a format hopnav reads through assimp (" + assimp_format_list() + ")");
  }
  return true;
}

}  // namespace hopnav::mesh::detail
