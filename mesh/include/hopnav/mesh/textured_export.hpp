#pragma once
/// Writing a body with a texture atlas and per-vertex fields in the formats viewers open: binary
/// glTF 2.0 with the PNG embedded, OBJ + MTL + PNG (both through assimp's exporters), and binary
/// PLY with one float property per field (ParaView, MeshLab, CloudCompare).
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::mesh {

/// A mesh whose vertices are split wherever the texture coordinates differ (along atlas seams),
/// as viewers need: one uv per vertex.
struct UvMesh {
  Points3 positions;                ///< [m]
  Faces faces;
  Eigen::MatrixX2d uv;               ///< per vertex, OBJ convention (origin bottom-left, v up)
  Eigen::VectorXi source_vertex;     ///< the original vertex of each split vertex
};

/// Splits `mesh` by its per-corner uv (row 3f + k: corner k of face f). Throws InputError for a
/// corner_uv of the wrong size or with non-finite entries.
UvMesh split_by_uv(const TriMesh& mesh, const Eigen::MatrixX2d& corner_uv);

/// Writes the textured mesh: ".glb" (binary glTF 2.0, the PNG embedded as the base-colour
/// texture) or ".obj" (with `<stem>.mtl` and `<stem>.png` beside it, map_Kd naming the PNG).
/// `png` holds the texture file's bytes. Each file is written completely before it replaces an
/// existing one. Returns the files written. Throws InputError for another extension or an
/// unwritable destination, InternalError when assimp fails.
std::vector<std::filesystem::path> save_textured_mesh(const TriMesh& mesh, const Eigen::MatrixX2d& corner_uv, const std::string& png,
                                                      const std::filesystem::path& path);

/// Per-vertex named fields (one column each, one row per vertex).
struct VertexFieldTable {
  std::vector<std::string> names;  ///< PLY identifiers: letters, digits, '_'
  Eigen::MatrixXd values;          ///< num_vertices × names.size()
};

/// Writes binary little-endian PLY: vertices (float x, y, z [m], then one float property per
/// field) and triangles. Written by hand because assimp's PLY exporter cannot carry named scalar
/// properties. Atomic. Throws InputError for bad names or sizes.
void save_ply_with_fields(const TriMesh& mesh, const VertexFieldTable& fields, const std::filesystem::path& path);

/// Reads a PLY written by save_ply_with_fields (or any binary little-endian or ASCII PLY with
/// scalar vertex properties and triangle faces): the mesh and every vertex property but x, y, z.
/// Throws InputError naming the file for anything else or a truncated file.
TriMesh load_ply_with_fields(const std::filesystem::path& path, VertexFieldTable& fields);

}  // namespace hopnav::mesh
