// libFuzzer target: parse_pds_tab must only ever return a mesh or throw InputError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/parsers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hopnav::mesh::ParseNotes notes;
  try {
    const hopnav::mesh::TriMesh mesh = hopnav::mesh::parse_pds_tab(text, "fuzz", notes);
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      for (int c = 0; c < 3; ++c) {
        if (mesh.faces(f, c) < 0 || mesh.faces(f, c) >= mesh.num_vertices()) __builtin_trap();
      }
    }
  } catch (const hopnav::InputError&) {
  }
  return 0;
}
