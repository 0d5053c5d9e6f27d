#pragma once
// Private: the only place assimp types are seen.
#include <filesystem>
#include <string>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::mesh::detail {

/// Triangles of every mesh in the file, node transforms applied, in file units, read by assimp's
/// importers for extension `ext` only (so that no other importer ever guesses at the content).
/// Point and line primitives are skipped; `points_only` is set when the file has points but no
/// triangles. Called inside run_isolated (load.cpp): assimp may abort on what the format checks
/// did not catch.
TriMesh read_with_assimp(const std::filesystem::path& path, const std::string& ext,
                         std::vector<std::string>& notes, bool& points_only);

/// Encodes `mesh` with an assimp exporter ("objnomtl", "plyb", "stlb"); returns the file bytes.
std::string encode_with_assimp(const TriMesh& mesh, const std::string& format_id,
                               const std::string& destination);

}  // namespace hopnav::mesh::detail
