#include "hopnav/mesh/load.hpp"

#include <array>
#include <cctype>
#include <cstring>
#include <cmath>
#include <optional>
#include <sstream>

#include "assimp_io.hpp"
#include "format_checks.hpp"
#include "isolated.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/parsers.hpp"
#include "hopnav/mesh/point_cloud.hpp"

namespace hopnav::mesh {

namespace fs = std::filesystem;

Units parse_units(const std::string& text) {
  if (text == "km") return Units::km;
  if (text == "m") return Units::m;
  if (text == "auto") return Units::automatic;
  throw InputError("--units", "expected km, m or auto, got '" + text + "'");
}

std::string UnitsChoice::line() const {
  std::ostringstream s;
  s << "units: " << name();
  if (detected) {
    s << " (auto: largest extent " << largest_extent_in_file << (km ? " < " : " >= ") << auto_km_below
      << ")";
  } else {
    s << " (given)";
  }
  return s.str();
}

UnitsChoice choose_units(double largest_extent, const LoadOptions& options) {
  UnitsChoice u;
  u.largest_extent_in_file = largest_extent;
  u.auto_km_below = options.auto_km_below;
  switch (options.units) {
    case Units::km: u.km = true; break;
    case Units::m: u.km = false; break;
    case Units::automatic:
      u.km = largest_extent < options.auto_km_below;
      u.detected = true;
      break;
  }
  return u;
}

namespace {

enum class Format { pds_tab, plate, tetgen, icq, assimp, unknown };

/// Guesses a text format from its first meaningful line.
Format sniff(std::string_view text) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find_first_of("\r\n", pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    std::array<std::string_view, 4> tokens{};
    std::size_t count = 0;
    std::size_t i = 0;
    while (i < line.size() && count < tokens.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
      if (j > i) tokens[count++] = line.substr(i, j - i);
      i = j;
    }
    if (count == 0) continue;
    auto is_int = [](std::string_view t) {
      return !t.empty() && t.find_first_not_of("+0123456789") == std::string_view::npos;
    };
    if (tokens[0] == "v" || tokens[0] == "V") return Format::pds_tab;
    if (count == 2 && is_int(tokens[0]) && is_int(tokens[1])) return Format::plate;
    if (count == 1 && is_int(tokens[0])) return Format::icq;
    return Format::unknown;
  }
  return Format::unknown;
}

bool looks_binary(std::string_view text) {
  const std::size_t n = std::min<std::size_t>(text.size(), 4096);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == 0 || (c < 32 && c != '\n' && c != '\r' && c != '\t' && c != '\f')) return true;
  }
  return false;
}

/// A file of one of the formats assimp reads for hopnav: checked first (format_checks.hpp), then
/// read by assimp in a child process; a PLY assimp declines goes to PCL's reader the same way.
TriMesh read_assimp_format(const fs::path& path, const std::string& ext, const std::string& text, ParseNotes& notes,
                           std::string& format) {
  const std::string name = path.string();
  const bool assimp_reads_it = detail::check_before_assimp(ext, text, name);
  std::string upper = ext;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  bool points_only = false;
  TriMesh mesh;
  format = ext + " (assimp)";
  // Why assimp did not read it, when PCL's PLY reader (independent of assimp's data-dependent
  // PLY bugs) is to try instead.
  std::optional<std::string> assimp_problem;
  if (!assimp_reads_it) assimp_problem = "binary data starting with a line-end byte (assimp issue #5341)";
  if (assimp_reads_it) {
    try {
      const std::string reply = detail::run_isolated(name, text.size(), "assimp's " + upper + " importer", [&] {
        std::vector<std::string> child_notes;
        bool child_points = false;
        const TriMesh m = detail::read_with_assimp(path, ext, child_notes, child_points);
        return detail::pack_mesh(m, child_notes, child_points);
      });
      mesh = detail::unpack_mesh(reply, notes, points_only);
    } catch (const InputError& e) {
      if (ext != "ply") throw;
      assimp_problem = e.problem();
    }
  }
  if (assimp_problem) {
    const std::string reply = detail::run_isolated(name, text.size(), "PCL's PLY reader", [&] {
      auto read = read_ply_with_pcl(path);
      if (!read) throw InputError(name, *assimp_problem);
      return detail::pack_mesh(*read, {}, false);
    });
    bool unused = false;
    mesh = detail::unpack_mesh(reply, notes, unused);
    notes.push_back(std::string(assimp_reads_it ? "read with PCL's PLY reader (assimp: " : "read with PCL's PLY reader (not assimp: ") +
                    *assimp_problem + ")");
    format = "ply (pcl)";
  }
  if (points_only) {
    throw InputError(name, "has " + std::to_string(mesh.num_vertices()) +
                               " points but no faces: a point cloud (reconstruct a surface with `hopnav convert`)");
  }
  return mesh;
}

}  // namespace

LoadedMesh load_mesh(const fs::path& path, const LoadOptions& options) {
  const std::string name = path.string();
  const std::string ext = core::lower_extension(path);
  LoadedMesh out;
  ParseNotes notes;

  if (ext == "node" || ext == "face") {
    fs::path base = path;
    base.replace_extension();
    const std::string node_text = core::read_file(fs::path(base).replace_extension(".node"));
    const std::string face_text = core::read_file(fs::path(base).replace_extension(".face"));
    out.mesh = parse_tetgen(node_text, face_text, base.string(), notes);
    out.format = "tetgen";
  } else {
    const std::string text = core::read_file(path);  // checks existence, directory, size
    if (text.empty()) throw InputError(name, "empty file");
    Format format = Format::unknown;
    if (ext == "icq") {
      format = Format::icq;
    } else if (detail::is_assimp_format(ext)) {
      format = Format::assimp;
    } else if (!looks_binary(text)) {
      format = sniff(text);
    }
    switch (format) {
      case Format::pds_tab:
        out.mesh = parse_pds_tab(text, name, notes);
        out.format = "pds-tab";
        break;
      case Format::plate:
        out.mesh = parse_plate(text, name, notes);
        out.format = "plate";
        break;
      case Format::icq:
        out.mesh = parse_icq(text, name, notes);
        out.format = "icq";
        break;
      case Format::assimp:
        out.mesh = read_assimp_format(path, ext, text, notes, out.format);
        break;
      case Format::tetgen:
      case Format::unknown:
        throw InputError(name, "unrecognized shape format" +
                                   (ext.empty() ? std::string(" (no extension)")
                                                : " for extension '." + ext + "'") +
                                   (looks_binary(text) ? " (binary content)" : "") + "; hopnav reads " +
                                   detail::assimp_format_list() +
                                   ", PDS .tab, plate (nv nf), TetGen .node/.face and ICQ");
    }
  }
  TriMesh& mesh = out.mesh;
  if (mesh.num_faces() == 0) throw InputError(name, "no faces");
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    if (!mesh.vertices.row(i).allFinite()) {
      throw InputError(name, "vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
  if (const Eigen::Index dropped = drop_unused_vertices(mesh); dropped > 0) {
    notes.push_back("dropped " + std::to_string(dropped) + " unused vertices");
  }
  if (const Eigen::Index welded = weld_exact_duplicates(mesh); welded > 0) {
    notes.push_back("welded " + std::to_string(welded) + " exactly duplicated vertices");
  }

  out.units = choose_units(bounding_box(mesh.vertices).extent().maxCoeff(), options);
  mesh.vertices *= out.units.to_metres();
  out.notes = std::move(notes);
  return out;
}

void save_mesh(const TriMesh& mesh, const fs::path& path) {
  const std::string ext = core::lower_extension(path);
  std::string format_id;
  if (ext == "obj") {
    format_id = "objnomtl";
  } else if (ext == "ply") {
    format_id = "plyb";
    // assimp 5.2 skips a 0x0a or 0x0d byte right after "end_header" when reading binary PLY
    // (assimp issue #5341), shifting every value: make sure the first byte of the first vertex is
    // neither, by moving a vertex whose x does not start with one to the front.
    auto first_byte = [&](Eigen::Index v) {
      const float x = static_cast<float>(mesh.vertices(v, 0));
      unsigned char b[4];
      std::memcpy(b, &x, 4);
      return b[0];
    };
    if (mesh.num_vertices() > 1 && (first_byte(0) == 0x0a || first_byte(0) == 0x0d)) {
      Eigen::Index k = 1;
      while (k < mesh.num_vertices() && (first_byte(k) == 0x0a || first_byte(k) == 0x0d)) ++k;
      if (k < mesh.num_vertices()) {
        TriMesh copy = mesh;
        copy.vertices.row(0).swap(copy.vertices.row(k));
        for (Eigen::Index f = 0; f < copy.num_faces(); ++f) {
          for (int c = 0; c < 3; ++c) {
            if (copy.faces(f, c) == 0) {
              copy.faces(f, c) = static_cast<std::int32_t>(k);
            } else if (copy.faces(f, c) == k) {
              copy.faces(f, c) = 0;
            }
          }
        }
        core::write_file_atomically(path, detail::encode_with_assimp(copy, format_id, path.string()));
        return;
      }
    }
  } else if (ext == "stl") {
    format_id = "stlb";
  } else {
    throw InputError(path.string(), "cannot write '." + ext + "': use .obj, .ply or .stl");
  }
  core::write_file_atomically(path, detail::encode_with_assimp(mesh, format_id, path.string()));
}

}  // namespace hopnav::mesh
