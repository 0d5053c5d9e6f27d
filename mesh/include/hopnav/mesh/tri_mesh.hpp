#pragma once
/// The triangle mesh every hopnav module works on.
#include "hopnav/core/matrix_types.hpp"
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace hopnav::mesh {

/// Kept for one release: every module now names n×3 rows hopnav::Points3 (core/matrix_types.hpp).
using Vertices [[deprecated("use hopnav::Points3")]] = Points3;
/// m×3 vertex indices (0-based), row-major, counter-clockwise seen from outside.
using Faces = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// A triangle mesh in the body-fixed frame. Vertices in metres. Faces are triangles indexing
/// `vertices`; a closed, outward mesh has positive signed volume.
struct TriMesh {
  Points3 vertices;
  Faces faces;

  [[nodiscard]] Eigen::Index num_vertices() const { return vertices.rows(); }
  [[nodiscard]] Eigen::Index num_faces() const { return faces.rows(); }
};

/// Axis-aligned bounding box of the vertices [m]; min = max = 0 for an empty mesh.
struct Box3 {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  [[nodiscard]] Eigen::Vector3d extent() const { return max - min; }
};

/// Bounding box of all vertices [m] (non-finite coordinates are skipped).
Box3 bounding_box(const Points3& vertices);

/// Merges vertices with bit-identical coordinates (treating -0 and +0 alike) and rewrites the
/// faces. Returns the number of vertices removed.
Eigen::Index weld_exact_duplicates(TriMesh& mesh);

/// Removes vertices that no face references and renumbers the faces. Returns the number removed.
Eigen::Index drop_unused_vertices(TriMesh& mesh);

/// Reverses the winding of every face (inward ↔ outward).
void flip_orientation(TriMesh& mesh);

/// A 128-bit content digest (32 hex digits) of the vertices and faces, for matching stored tables
/// and datasets to the body they were made from. Not cryptographic.
std::string mesh_digest(const TriMesh& mesh);

/// The centroid of face f [mesh units, the mesh's frame].
inline Eigen::Vector3d face_centroid(const TriMesh& mesh, Eigen::Index f) {
  return (mesh.vertices.row(mesh.faces(f, 0)) + mesh.vertices.row(mesh.faces(f, 1)) + mesh.vertices.row(mesh.faces(f, 2))).transpose() / 3.0;
}
/// Area-weighted unit face normals (m×3, dimensionless) and face areas [m²].
void face_normals_and_areas(const TriMesh& mesh, Eigen::MatrixX3d& normals, Eigen::VectorXd& areas);
/// Area-weighted vertex normals (unit, outward for an outward mesh; a vertex with no area gets +z).
Points3 area_weighted_vertex_normals(const TriMesh& mesh);

}  // namespace hopnav::mesh
