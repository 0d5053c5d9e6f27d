#pragma once
// Small mesh builders shared by the tests.
#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::test {

/// Unit cube [0,1]^3 (or scaled box), 8 vertices, 12 outward faces.
/// Two triangles forming a square of side 2·half at z = 0, normal +z.
inline mesh::TriMesh plate(double half) {
  mesh::TriMesh m;
  m.vertices.resize(4, 3);
  m.vertices << -half, -half, 0, half, -half, 0, half, half, 0, -half, half, 0;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 2, 3;
  return m;
}

inline mesh::TriMesh box_mesh(double sx = 1.0, double sy = 1.0, double sz = 1.0, double ox = 0.0) {
  mesh::TriMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    m.vertices.row(i) << ox + sx * (i & 1), sy * ((i >> 1) & 1), sz * ((i >> 2) & 1);
  }
  m.faces.resize(12, 3);
  m.faces << 0, 2, 1, 1, 2, 3,  // z = 0 (normal -z)
      4, 5, 6, 5, 7, 6,         // z = 1
      0, 1, 4, 1, 5, 4,         // y = 0
      2, 6, 3, 3, 6, 7,         // y = 1
      0, 4, 2, 2, 4, 6,         // x = 0
      1, 3, 5, 3, 7, 5;         // x = 1
  return m;
}

/// The mesh as PDS `v`/`f` text, 1-based.
inline std::string to_pds_tab(const mesh::TriMesh& m, int base = 1) {
  std::ostringstream s;
  s.precision(17);
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    s << "v " << m.vertices(i, 0) << " " << m.vertices(i, 1) << " " << m.vertices(i, 2) << "\n";
  }
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    s << "f " << m.faces(f, 0) + base << " " << m.faces(f, 1) + base << " " << m.faces(f, 2) + base << "\n";
  }
  return s.str();
}

/// Vertices sorted lexicographically, for comparing geometry regardless of numbering.
inline std::vector<std::array<double, 3>> sorted_vertices(const mesh::TriMesh& m) {
  std::vector<std::array<double, 3>> v;
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) v.push_back({m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2)});
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace hopnav::test
