// libFuzzer target: parse_tetgen must only ever return a mesh or throw InputError. The input is
// split at its first NUL byte into the .node and .face texts.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/parsers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const std::size_t split = all.find('\0');
  const std::string_view node = all.substr(0, split);
  const std::string_view face = split == std::string_view::npos ? std::string_view() : all.substr(split + 1);
  hopnav::mesh::ParseNotes notes;
  try {
    const hopnav::mesh::TriMesh mesh = hopnav::mesh::parse_tetgen(node, face, "fuzz", notes);
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      for (int c = 0; c < 3; ++c) {
        if (mesh.faces(f, c) < 0 || mesh.faces(f, c) >= mesh.num_vertices()) __builtin_trap();
      }
    }
  } catch (const hopnav::InputError&) {
  }
  return 0;
}
