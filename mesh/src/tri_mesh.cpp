#include "hopnav/mesh/tri_mesh.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <unordered_map>

namespace hopnav::mesh {

Box3 bounding_box(const Points3& vertices) {
  Box3 box;
  bool first = true;
  for (Eigen::Index i = 0; i < vertices.rows(); ++i) {
    const Eigen::Vector3d p = vertices.row(i).transpose();
    if (!p.allFinite()) continue;
    if (first) {
      box.min = box.max = p;
      first = false;
    } else {
      box.min = box.min.cwiseMin(p);
      box.max = box.max.cwiseMax(p);
    }
  }
  return box;
}

namespace {

struct PositionKey {
  std::uint64_t bits[3];
  bool operator==(const PositionKey& o) const {
    return bits[0] == o.bits[0] && bits[1] == o.bits[1] && bits[2] == o.bits[2];
  }
};

struct PositionHash {
  std::size_t operator()(const PositionKey& k) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (std::uint64_t b : k.bits) {
      h ^= b + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    }
    return static_cast<std::size_t>(h);
  }
};

PositionKey key_of(const Points3& v, Eigen::Index i) {
  PositionKey k{};
  for (int c = 0; c < 3; ++c) {
    double x = v(i, c);
    if (x == 0.0) x = 0.0;  // -0 and +0 are the same position
    std::memcpy(&k.bits[c], &x, sizeof x);
  }
  return k;
}

}  // namespace

Eigen::Index weld_exact_duplicates(TriMesh& mesh) {
  const Eigen::Index n = mesh.num_vertices();
  std::unordered_map<PositionKey, std::int32_t, PositionHash> first_index;
  first_index.reserve(static_cast<std::size_t>(n));
  std::vector<std::int32_t> remap(static_cast<std::size_t>(n));
  Points3 kept(n, 3);
  std::int32_t count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    auto [it, inserted] = first_index.try_emplace(key_of(mesh.vertices, i), count);
    if (inserted) {
      kept.row(count) = mesh.vertices.row(i);
      ++count;
    }
    remap[static_cast<std::size_t>(i)] = it->second;
  }
  const Eigen::Index removed = n - count;
  if (removed == 0) return 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      mesh.faces(f, c) = remap[static_cast<std::size_t>(mesh.faces(f, c))];
    }
  }
  mesh.vertices = kept.topRows(count);
  return removed;
}

Eigen::Index drop_unused_vertices(TriMesh& mesh) {
  const Eigen::Index n = mesh.num_vertices();
  std::vector<std::int32_t> remap(static_cast<std::size_t>(n), -1);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) remap[static_cast<std::size_t>(mesh.faces(f, c))] = 0;
  }
  std::int32_t count = 0;
  for (auto& r : remap) {
    if (r == 0) r = count++;
  }
  const Eigen::Index removed = n - count;
  if (removed == 0) return 0;
  Points3 kept(count, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (remap[static_cast<std::size_t>(i)] >= 0) {
      kept.row(remap[static_cast<std::size_t>(i)]) = mesh.vertices.row(i);
    }
  }
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      mesh.faces(f, c) = remap[static_cast<std::size_t>(mesh.faces(f, c))];
    }
  }
  mesh.vertices = std::move(kept);
  return removed;
}

std::string mesh_digest(const TriMesh& mesh) {
  // Two independent 64-bit FNV-1a streams over the raw coordinate and index bytes.
  std::uint64_t h1 = 0xcbf29ce484222325ULL, h2 = 0x84222325cbf29ce4ULL;
  auto feed = [&](const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) {
      h1 = (h1 ^ p[i]) * 0x100000001b3ULL;
      h2 = (h2 ^ p[i]) * 0x100000001b3ULL ^ (h2 >> 29);
    }
  };
  const std::int64_t counts[2] = {mesh.num_vertices(), mesh.num_faces()};
  feed(counts, sizeof counts);
  feed(mesh.vertices.data(), static_cast<std::size_t>(mesh.vertices.size()) * sizeof(double));
  feed(mesh.faces.data(), static_cast<std::size_t>(mesh.faces.size()) * sizeof(std::int32_t));
  char text[33];
  std::snprintf(text, sizeof text, "%016llx%016llx", static_cast<unsigned long long>(h1), static_cast<unsigned long long>(h2));
  return text;
}

void flip_orientation(TriMesh& mesh) { mesh.faces.col(1).swap(mesh.faces.col(2)); }

void face_normals_and_areas(const TriMesh& mesh, Eigen::MatrixX3d& normals,
                            Eigen::VectorXd& areas) {
  const Eigen::Index m = mesh.num_faces();
  normals.resize(m, 3);
  areas.resize(m);
  for (Eigen::Index f = 0; f < m; ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    areas(f) = 0.5 * len;
    normals.row(f) = (len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero()).transpose();
  }
}

Points3 area_weighted_vertex_normals(const TriMesh& mesh) {
  Eigen::MatrixX3d face_normals;
  Eigen::VectorXd areas;
  face_normals_and_areas(mesh, face_normals, areas);
  Points3 n = Points3::Zero(mesh.num_vertices(), 3);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) n.row(mesh.faces(f, c)) += areas(f) * face_normals.row(f);
  }
  for (Eigen::Index v = 0; v < n.rows(); ++v) {
    const double len = n.row(v).norm();
    n.row(v) = len > 0.0 ? Eigen::RowVector3d(n.row(v) / len) : Eigen::RowVector3d(0.0, 0.0, 1.0);
  }
  return n;
}

}  // namespace hopnav::mesh
