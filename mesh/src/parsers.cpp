// Hand-written parsers for the four planetary formats assimp lacks (PDS .tab, "nv nf" plate,
// TetGen .node/.face, Gaskell ICQ). Written by hand because no available library reads them.
// Every loop is bounded by the input size and every count is checked against the lines actually
// present before anything is allocated, so malformed or hostile files cannot crash or hang us.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/parsers.hpp"
#include "union_find.hpp"

namespace hopnav::mesh {
namespace {

constexpr std::size_t kMaxTokens = 16;

/// Splits text into lines (LF, CRLF or CR) and lines into whitespace/comma separated tokens.
class LineCursor {
 public:
  LineCursor(std::string_view text, const std::string& source, bool hash_comments)
      : text_(text), source_(source), hash_comments_(hash_comments) {}

  /// Advances to the next line with at least one token. False at the end of the text.
  bool next() {
    while (pos_ < text_.size()) {
      std::size_t end = text_.find_first_of("\r\n", pos_);
      if (end == std::string_view::npos) end = text_.size();
      std::string_view line = text_.substr(pos_, end - pos_);
      pos_ = end;
      if (pos_ < text_.size() && text_[pos_] == '\r') ++pos_;
      if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
      ++line_number_;
      if (hash_comments_) {
        const std::size_t hash = line.find('#');
        if (hash != std::string_view::npos) line = line.substr(0, hash);
      }
      tokenize(line);
      if (count_ > 0) return true;
    }
    return false;
  }

  [[nodiscard]] std::size_t count() const { return count_; }
  [[nodiscard]] bool too_many() const { return too_many_; }
  [[nodiscard]] std::string_view token(std::size_t i) const { return tokens_[i]; }
  [[nodiscard]] std::size_t line_number() const { return line_number_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(source_, "line " + std::to_string(line_number_) + ": " + what);
  }

  double number(std::size_t i) const {
    std::string_view t = tokens_[i];
    // Fortran writes exponents as D (1.0D+03); from_chars wants E.
    std::array<char, 64> buffer{};
    if (t.size() >= buffer.size()) fail("number too long: '" + shorten(t) + "'");
    std::copy(t.begin(), t.end(), buffer.begin());
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (buffer[k] == 'D' || buffer[k] == 'd') buffer[k] = 'E';
    }
    const char* first = buffer.data();
    const char* last = buffer.data() + t.size();
    if (first != last && *first == '+') ++first;  // from_chars rejects a leading '+'
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec == std::errc::result_out_of_range) fail("number out of range: '" + shorten(t) + "'");
    if (ec != std::errc() || ptr != last) fail("not a number: '" + shorten(t) + "'");
    if (!std::isfinite(value)) fail("non-finite coordinate '" + shorten(t) + "'");
    return value;
  }

  std::int64_t integer(std::size_t i) const {
    std::string_view t = tokens_[i];
    const char* first = t.data();
    const char* last = t.data() + t.size();
    if (first != last && *first == '+') ++first;
    std::int64_t value = 0;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec == std::errc::result_out_of_range) fail("integer out of range: '" + shorten(t) + "'");
    if (ec != std::errc() || ptr != last) fail("not an integer: '" + shorten(t) + "'");
    return value;
  }

  /// Number of lines from the current position to the end (an upper bound on rows left).
  [[nodiscard]] std::size_t lines_left() const {
    // Counting both CR and LF over-counts CRLF files, which is harmless for an upper bound.
    const auto rest = text_.substr(pos_);
    return static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '\n') +
                                    std::count(rest.begin(), rest.end(), '\r')) + 1;
  }

  static std::string shorten(std::string_view t) {
    std::string s(t.substr(0, 24));
    for (char& c : s) {
      if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
    }
    return t.size() > 24 ? s + "..." : s;
  }

 private:
  void tokenize(std::string_view line) {
    count_ = 0;
    too_many_ = false;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_separator(line[i])) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && !is_separator(line[j])) ++j;
      if (count_ == kMaxTokens) {
        too_many_ = true;
        return;
      }
      tokens_[count_++] = line.substr(i, j - i);
      i = j;
    }
  }
  static bool is_separator(char c) {
    return c == ' ' || c == '\t' || c == ',' || c == '\f' || c == '\v';
  }

  std::string_view text_;
  const std::string& source_;
  bool hash_comments_;
  std::size_t pos_ = 0;
  std::size_t line_number_ = 0;
  std::array<std::string_view, kMaxTokens> tokens_{};
  std::size_t count_ = 0;
  bool too_many_ = false;
};

constexpr std::int64_t kMaxVertices = std::numeric_limits<std::int32_t>::max() / 2;

void expect_tokens(const LineCursor& in, std::size_t lo, std::size_t hi, const char* what) {
  if (in.too_many() || in.count() < lo || in.count() > hi) {
    in.fail(std::string("expected ") + what + ", found " +
            (in.too_many() ? std::string("too many") : std::to_string(in.count())) + " fields");
  }
}

/// Converts raw (file-numbered) indices to 0-based, checking the range; `lines` gives the line of
/// each face for the error message.
Faces finish_faces(const std::vector<std::array<std::int64_t, 3>>& raw,
                   const std::vector<std::size_t>& lines, std::int64_t base, std::int64_t nv,
                   const std::string& source) {
  Faces faces(static_cast<Eigen::Index>(raw.size()), 3);
  for (std::size_t f = 0; f < raw.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const std::int64_t k = raw[f][static_cast<std::size_t>(c)] - base;
      if (k < 0 || k >= nv) {
        throw InputError(source, "line " + std::to_string(lines[f]) + ": vertex index " +
                                     std::to_string(raw[f][static_cast<std::size_t>(c)]) +
                                     " out of range (" + std::to_string(base) + ".." +
                                     std::to_string(nv - 1 + base) + ")");
      }
      faces(static_cast<Eigen::Index>(f), c) = static_cast<std::int32_t>(k);
    }
  }
  return faces;
}

std::int64_t read_index(const LineCursor& in, std::size_t i) {
  const std::int64_t k = in.integer(i);
  if (k < 0) in.fail("negative vertex index " + std::to_string(k));
  return k;
}

Points3 to_vertices(const std::vector<std::array<double, 3>>& rows) {
  Points3 v(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (int c = 0; c < 3; ++c) v(static_cast<Eigen::Index>(i), c) = rows[i][static_cast<std::size_t>(c)];
  }
  return v;
}

void require_nonempty(const std::string& source, std::size_t nv, std::size_t nf) {
  if (nv == 0 && nf == 0) throw InputError(source, "no vertices and no facets (empty file?)");
  if (nv == 0) throw InputError(source, "no vertices");
  if (nf == 0) throw InputError(source, "no facets");
}

}  // namespace

TriMesh parse_pds_tab(std::string_view text, const std::string& source, ParseNotes& notes) {
  LineCursor in(text, source, false);
  std::vector<std::array<double, 3>> verts;
  std::vector<std::array<std::int64_t, 3>> faces;
  std::vector<std::size_t> face_lines;
  std::int64_t min_index = std::numeric_limits<std::int64_t>::max();
  while (in.next()) {
    const std::string_view tag = in.token(0);
    if (tag == "v" || tag == "V") {
      expect_tokens(in, 4, 4, "'v x y z'");
      if (static_cast<std::int64_t>(verts.size()) >= kMaxVertices) in.fail("too many vertices");
      verts.push_back({in.number(1), in.number(2), in.number(3)});
    } else if (tag == "f" || tag == "F") {
      expect_tokens(in, 4, 4, "'f i j k'");
      std::array<std::int64_t, 3> f{read_index(in, 1), read_index(in, 2), read_index(in, 3)};
      min_index = std::min({min_index, f[0], f[1], f[2]});
      faces.push_back(f);
      face_lines.push_back(in.line_number());
    } else {
      in.fail("expected a 'v x y z' or 'f i j k' line, found '" + LineCursor::shorten(tag) + "'");
    }
  }
  require_nonempty(source, verts.size(), faces.size());
  const std::int64_t base = min_index == 0 ? 0 : 1;
  notes.push_back(base == 0 ? "facet indices are 0-based (an index 0 occurs)"
                            : "facet indices are 1-based (no index 0 occurs)");
  TriMesh mesh;
  mesh.faces = finish_faces(faces, face_lines, base, static_cast<std::int64_t>(verts.size()), source);
  mesh.vertices = to_vertices(verts);
  return mesh;
}

TriMesh parse_plate(std::string_view text, const std::string& source, ParseNotes& notes) {
  LineCursor in(text, source, false);
  if (!in.next()) throw InputError(source, "empty file");
  expect_tokens(in, 2, 2, "a header 'nv nf'");
  const std::int64_t nv = in.integer(0);
  const std::int64_t nf = in.integer(1);
  if (nv <= 0 || nf <= 0) in.fail("header counts must be positive, found " + std::to_string(nv) + " " + std::to_string(nf));
  const std::size_t lines = in.lines_left();
  if (nv > kMaxVertices || nf > 2 * kMaxVertices ||
      static_cast<std::uint64_t>(nv) + static_cast<std::uint64_t>(nf) > lines) {
    in.fail("header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
            " facets but only " + std::to_string(lines) + " lines follow (truncated file or bad header)");
  }
  std::vector<std::array<double, 3>> verts;
  verts.reserve(static_cast<std::size_t>(nv));
  for (std::int64_t i = 0; i < nv; ++i) {
    if (!in.next()) {
      throw InputError(source, "truncated: expected " + std::to_string(nv) + " vertex rows, found " +
                                   std::to_string(i));
    }
    expect_tokens(in, 3, 4, "a vertex row 'x y z' or 'n x y z'");
    const std::size_t o = in.count() - 3;
    verts.push_back({in.number(o), in.number(o + 1), in.number(o + 2)});
  }
  std::vector<std::array<std::int64_t, 3>> faces;
  std::vector<std::size_t> face_lines;
  faces.reserve(static_cast<std::size_t>(nf));
  std::int64_t min_index = std::numeric_limits<std::int64_t>::max();
  for (std::int64_t i = 0; i < nf; ++i) {
    if (!in.next()) {
      throw InputError(source, "truncated: expected " + std::to_string(nf) + " facet rows, found " +
                                   std::to_string(i));
    }
    expect_tokens(in, 3, 4, "a facet row 'i j k' or 'n i j k'");
    const std::size_t o = in.count() - 3;
    std::array<std::int64_t, 3> f{read_index(in, o), read_index(in, o + 1), read_index(in, o + 2)};
    min_index = std::min({min_index, f[0], f[1], f[2]});
    faces.push_back(f);
    face_lines.push_back(in.line_number());
  }
  if (in.next()) in.fail("unexpected content after the last of " + std::to_string(nf) + " facet rows");
  const std::int64_t base = min_index == 0 ? 0 : 1;
  if (base == 0) notes.push_back("facet indices are 0-based (an index 0 occurs)");
  TriMesh mesh;
  mesh.faces = finish_faces(faces, face_lines, base, nv, source);
  mesh.vertices = to_vertices(verts);
  return mesh;
}

TriMesh parse_tetgen(std::string_view node_text, std::string_view face_text,
                     const std::string& source, ParseNotes& notes) {
  const std::string node_source = source + ".node";
  const std::string face_source = source + ".face";
  LineCursor nodes(node_text, node_source, true);
  if (!nodes.next()) throw InputError(node_source, "empty file");
  expect_tokens(nodes, 1, 4, "a header '<#points> <dim> <#attributes> <#markers>'");
  const std::int64_t nv = nodes.integer(0);
  const std::int64_t dim = nodes.count() > 1 ? nodes.integer(1) : 3;
  const std::int64_t nattr = nodes.count() > 2 ? nodes.integer(2) : 0;
  const std::int64_t nmark = nodes.count() > 3 ? nodes.integer(3) : 0;
  if (dim != 3) nodes.fail("dimension must be 3, found " + std::to_string(dim));
  if (nattr < 0 || nattr > 8 || nmark < 0 || nmark > 1) nodes.fail("bad attribute or marker count");
  if (nv <= 0) nodes.fail("no points");
  if (nv > kMaxVertices || static_cast<std::uint64_t>(nv) > nodes.lines_left()) {
    nodes.fail("header declares " + std::to_string(nv) + " points but only " +
               std::to_string(nodes.lines_left()) + " lines follow");
  }
  std::vector<std::array<double, 3>> verts;
  verts.reserve(static_cast<std::size_t>(nv));
  std::int64_t base = 0;
  const auto row_tokens = static_cast<std::size_t>(4 + nattr + nmark);
  for (std::int64_t i = 0; i < nv; ++i) {
    if (!nodes.next()) {
      throw InputError(node_source, "truncated: expected " + std::to_string(nv) + " points, found " + std::to_string(i));
    }
    expect_tokens(nodes, row_tokens, row_tokens, "'<n> <x> <y> <z> [attributes] [marker]'");
    const std::int64_t number = nodes.integer(0);
    if (i == 0) {
      if (number != 0 && number != 1) nodes.fail("first point must be numbered 0 or 1");
      base = number;
    } else if (number != base + i) {
      nodes.fail("points must be numbered consecutively: expected " + std::to_string(base + i) +
                 ", found " + std::to_string(number));
    }
    verts.push_back({nodes.number(1), nodes.number(2), nodes.number(3)});
  }
  notes.push_back("TetGen numbering starts at " + std::to_string(base));

  LineCursor facets(face_text, face_source, true);
  if (!facets.next()) throw InputError(face_source, "empty file");
  expect_tokens(facets, 1, 2, "a header '<#faces> <#markers>'");
  const std::int64_t nf = facets.integer(0);
  const std::int64_t fmark = facets.count() > 1 ? facets.integer(1) : 0;
  if (nf <= 0) facets.fail("no faces");
  if (fmark < 0 || fmark > 1) facets.fail("marker count must be 0 or 1");
  if (nf > 2 * kMaxVertices || static_cast<std::uint64_t>(nf) > facets.lines_left()) {
    facets.fail("header declares " + std::to_string(nf) + " faces but only " +
                std::to_string(facets.lines_left()) + " lines follow");
  }
  std::vector<std::array<std::int64_t, 3>> faces;
  std::vector<std::size_t> face_lines;
  faces.reserve(static_cast<std::size_t>(nf));
  const auto face_tokens = static_cast<std::size_t>(4 + fmark);
  for (std::int64_t i = 0; i < nf; ++i) {
    if (!facets.next()) {
      throw InputError(face_source, "truncated: expected " + std::to_string(nf) + " faces, found " + std::to_string(i));
    }
    expect_tokens(facets, face_tokens, face_tokens, "'<n> <i> <j> <k> [marker]'");
    faces.push_back({read_index(facets, 1), read_index(facets, 2), read_index(facets, 3)});
    face_lines.push_back(facets.line_number());
  }
  TriMesh mesh;
  mesh.faces = finish_faces(faces, face_lines, base, nv, face_source);
  mesh.vertices = to_vertices(verts);
  return mesh;
}

TriMesh parse_icq(std::string_view text, const std::string& source, ParseNotes& notes) {
  LineCursor in(text, source, false);
  if (!in.next()) throw InputError(source, "empty file");
  expect_tokens(in, 1, 1, "a first line holding the resolution q");
  const std::int64_t q = in.integer(0);
  if (q < 1) in.fail("resolution q must be at least 1, found " + std::to_string(q));
  const std::size_t lines = in.lines_left();
  // 6(q+1)^2 rows must fit in the file; check before computing anything large.
  if (q > 20000 || static_cast<std::uint64_t>(6 * (q + 1) * (q + 1)) > lines) {
    in.fail("q = " + std::to_string(q) + " needs 6(q+1)^2 vertex rows but only " +
            std::to_string(lines) + " lines follow (truncated file or bad q)");
  }
  const std::int64_t n = q + 1;
  const std::int64_t rows = 6 * n * n;
  Points3 raw(rows, 3);
  for (std::int64_t r = 0; r < rows; ++r) {
    if (!in.next()) {
      throw InputError(source, "truncated: expected " + std::to_string(rows) + " vertex rows, found " + std::to_string(r));
    }
    expect_tokens(in, 3, 3, "a vertex row 'x y z'");
    for (int c = 0; c < 3; ++c) raw(r, c) = in.number(static_cast<std::size_t>(c));
  }
  if (in.next()) in.fail("unexpected content after the " + std::to_string(rows) + " vertex rows");

  auto v = [n](std::int64_t i, std::int64_t j, std::int64_t f) {
    return static_cast<std::int32_t>(f * n * n + j * n + i);
  };
  detail::DisjointSets sets(static_cast<std::size_t>(rows));
  for (std::int64_t k = 0; k <= q; ++k) {
    sets.join(v(k, q, 5), v(q - k, q, 3));
    sets.join(v(k, 0, 5), v(k, q, 1));
    sets.join(v(k, 0, 4), v(q, q - k, 0));
    sets.join(v(k, 0, 3), v(q - k, 0, 0));
    sets.join(v(k, 0, 2), v(0, k, 0));
    sets.join(v(k, 0, 1), v(k, q, 0));
    sets.join(v(q, k, 5), v(k, q, 4));
    sets.join(v(q, k, 4), v(0, k, 3));
    sets.join(v(q, k, 3), v(0, k, 2));
    sets.join(v(q, k, 2), v(0, k, 1));
    sets.join(v(0, k, 5), v(q - k, q, 2));
    sets.join(v(0, k, 4), v(q, k, 1));
  }
  std::vector<std::int32_t> compact(static_cast<std::size_t>(rows), -1);
  std::int32_t count = 0;
  double mismatch = 0.0;
  for (std::int64_t r = 0; r < rows; ++r) {
    const auto root = static_cast<std::int32_t>(sets.find(r));
    if (root == r) compact[static_cast<std::size_t>(r)] = count++;
    mismatch = std::max(mismatch, (raw.row(r) - raw.row(root)).norm());
  }
  TriMesh mesh;
  mesh.vertices.resize(count, 3);
  for (std::int64_t r = 0; r < rows; ++r) {
    if (compact[static_cast<std::size_t>(r)] >= 0) mesh.vertices.row(compact[static_cast<std::size_t>(r)]) = raw.row(r);
  }
  auto index = [&](std::int64_t i, std::int64_t j, std::int64_t f) {
    return compact[static_cast<std::size_t>(sets.find(v(i, j, f)))];
  };
  // Gaskell's quadrilaterals run clockwise in (i, j) seen from outside; split each along its
  // shorter diagonal.
  mesh.faces.resize(12 * q * q, 3);
  Eigen::Index face = 0;
  for (std::int64_t f = 0; f < 6; ++f) {
    for (std::int64_t j = 0; j < q; ++j) {
      for (std::int64_t i = 0; i < q; ++i) {
        const std::int32_t a = index(i, j, f), b = index(i + 1, j, f);
        const std::int32_t c = index(i + 1, j + 1, f), d = index(i, j + 1, f);
        const double ac = (mesh.vertices.row(a) - mesh.vertices.row(c)).squaredNorm();
        const double bd = (mesh.vertices.row(b) - mesh.vertices.row(d)).squaredNorm();
        if (ac <= bd) {
          mesh.faces.row(face++) << a, d, c;
          mesh.faces.row(face++) << a, c, b;
        } else {
          mesh.faces.row(face++) << a, d, b;
          mesh.faces.row(face++) << b, d, c;
        }
      }
    }
  }
  // Pick the outward winding from the sign of the enclosed volume (files written with the
  // opposite handedness exist).
  double volume6 = 0.0;
  for (Eigen::Index k = 0; k < mesh.num_faces(); ++k) {
    const Eigen::Vector3d p0 = mesh.vertices.row(mesh.faces(k, 0)).transpose();
    const Eigen::Vector3d p1 = mesh.vertices.row(mesh.faces(k, 1)).transpose();
    const Eigen::Vector3d p2 = mesh.vertices.row(mesh.faces(k, 2)).transpose();
    volume6 += p0.dot(p1.cross(p2));
  }
  if (volume6 < 0.0) {
    flip_orientation(mesh);
    notes.push_back("ICQ quadrilaterals are counter-clockwise in this file; winding reversed to face outward");
  }
  notes.push_back("ICQ q = " + std::to_string(q) + ": " + std::to_string(rows) + " rows joined into " +
                  std::to_string(count) + " vertices");
  if (mismatch > 0.0) {
    notes.push_back("redundant ICQ edge vertices differ by up to " + std::to_string(mismatch) +
                    " (file units); the first copy is used");
  }
  return mesh;
}

}  // namespace hopnav::mesh
