// Textured glTF/OBJ export re-imported with assimp, and the binary PLY with fields round-tripped.
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cstring>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/textured_export.hpp"
#include "mesh_builders.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::mesh;
using namespace hopnav::core;

namespace {

/// Every face its own small uv triangle in a grid of cells (an atlas with seams everywhere).
Eigen::MatrixX2d cell_atlas(const TriMesh& m) {
  const int n = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(m.num_faces()))));
  Eigen::MatrixX2d uv(3 * m.num_faces(), 2);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const double u0 = static_cast<double>(f % n) / n, v0 = static_cast<double>(f / n) / n, s = 0.8 / n;
    uv.row(3 * f) << u0, v0;
    uv.row(3 * f + 1) << u0 + s, v0;
    uv.row(3 * f + 2) << u0, v0 + s;
  }
  return uv;
}

/// Shared-vertex atlas: uv from the vertex position (no seams), so splitting keeps the count.
Eigen::MatrixX2d vertex_atlas(const TriMesh& m) {
  Eigen::MatrixX2d uv(3 * m.num_faces(), 2);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = m.vertices.row(m.faces(f, k));
      uv.row(3 * f + k) << 0.5 + 0.4 * p.x(), 0.5 + 0.4 * p.y() + 0.05 * p.z();
    }
  }
  return uv;
}

const std::string kPng = [] {
  // A real 2x1 PNG is not needed by the exporters; any bytes are carried through. Use PNG's
  // signature followed by a marker so the test can recognize them.
  return std::string("\x89PNG\r\n\x1a\nhopnav-texture-bytes", 28);
}();

/// Every (position, uv) pair of an imported mesh, sorted, for comparison with the UvMesh.
std::vector<std::array<float, 5>> corners(const aiMesh* m) {
  std::vector<std::array<float, 5>> out;
  for (unsigned i = 0; i < m->mNumVertices; ++i) {
    out.push_back({m->mVertices[i].x, m->mVertices[i].y, m->mVertices[i].z, m->mTextureCoords[0][i].x, m->mTextureCoords[0][i].y});
  }
  std::sort(out.begin(), out.end());
  return out;
}
std::vector<std::array<float, 5>> corners(const UvMesh& m) {
  std::vector<std::array<float, 5>> out;
  for (Eigen::Index i = 0; i < m.positions.rows(); ++i) {
    out.push_back({static_cast<float>(m.positions(i, 0)), static_cast<float>(m.positions(i, 1)), static_cast<float>(m.positions(i, 2)),
                   static_cast<float>(m.uv(i, 0)), static_cast<float>(m.uv(i, 1))});
  }
  std::sort(out.begin(), out.end());
  return out;
}

void expect_same_corners(const aiMesh* imported, const UvMesh& m) {
  const auto a = corners(imported), b = corners(m);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 5; ++k) ASSERT_NEAR(a[i][static_cast<std::size_t>(k)], b[i][static_cast<std::size_t>(k)], 2e-6f) << i;
  }
}

}  // namespace

TEST(SplitByUv, SplitsOnlyAtSeams) {
  const TriMesh m = geodesic_sphere(2);
  EXPECT_EQ(split_by_uv(m, vertex_atlas(m)).positions.rows(), m.num_vertices());
  const UvMesh cells = split_by_uv(m, cell_atlas(m));
  EXPECT_EQ(cells.positions.rows(), 3 * m.num_faces());
  for (Eigen::Index i = 0; i < cells.positions.rows(); ++i) {
    EXPECT_EQ(cells.positions.row(i), m.vertices.row(cells.source_vertex(i)));
  }
  EXPECT_THROW(split_by_uv(m, Eigen::MatrixX2d::Zero(5, 2)), InputError);
}

TEST(TexturedExport, GlbReimportsWithUvsTheEmbeddedTextureAndTheVertexCount) {
  test::TempDir dir;
  const TriMesh m = geodesic_sphere(3);
  const Eigen::MatrixX2d uv = cell_atlas(m);
  const auto written = save_textured_mesh(m, uv, kPng, dir / "body.glb");
  ASSERT_EQ(written.size(), 1u);
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile((dir / "body.glb").string(), aiProcess_ValidateDataStructure);
  ASSERT_NE(s, nullptr) << importer.GetErrorString();
  ASSERT_EQ(s->mNumMeshes, 1u);
  const aiMesh* a = s->mMeshes[0];
  ASSERT_TRUE(a->HasTextureCoords(0));
  EXPECT_EQ(a->mNumFaces, static_cast<unsigned>(m.num_faces()));
  expect_same_corners(a, split_by_uv(m, uv));
  ASSERT_EQ(s->mNumTextures, 1u);
  const aiTexture* t = s->mTextures[0];
  EXPECT_EQ(t->mHeight, 0u);
  ASSERT_EQ(t->mWidth, kPng.size());
  EXPECT_EQ(std::memcmp(t->pcData, kPng.data(), kPng.size()), 0);
  aiString path;
  const aiMaterial* mat = s->mMaterials[a->mMaterialIndex];
  ASSERT_TRUE(mat->GetTexture(aiTextureType_DIFFUSE, 0, &path) == AI_SUCCESS || mat->GetTexture(aiTextureType_BASE_COLOR, 0, &path) == AI_SUCCESS);
  EXPECT_EQ(std::string(path.C_Str()), "*0");
}

TEST(TexturedExport, ObjWritesMtlAndPngAndReimports) {
  test::TempDir dir;
  const TriMesh m = geodesic_sphere(3);
  const Eigen::MatrixX2d uv = cell_atlas(m);
  const auto written = save_textured_mesh(m, uv, kPng, dir / "map.obj");
  EXPECT_EQ(written.size(), 3u);
  EXPECT_EQ(read_file(dir / "map.png"), kPng);
  EXPECT_TRUE(std::filesystem::exists(dir / "map.mtl"));
  // Nothing else left behind (the staging folder is gone).
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator()), 3);
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile((dir / "map.obj").string(), aiProcess_JoinIdenticalVertices | aiProcess_ValidateDataStructure);
  ASSERT_NE(s, nullptr) << importer.GetErrorString();
  ASSERT_EQ(s->mNumMeshes, 1u);
  const aiMesh* a = s->mMeshes[0];
  ASSERT_TRUE(a->HasTextureCoords(0));
  expect_same_corners(a, split_by_uv(m, uv));
  aiString path;
  ASSERT_EQ(s->mMaterials[a->mMaterialIndex]->GetTexture(aiTextureType_DIFFUSE, 0, &path), AI_SUCCESS);
  EXPECT_EQ(std::string(path.C_Str()), "map.png");
  EXPECT_THROW(save_textured_mesh(m, uv, kPng, dir / "map.stl"), InputError);
  EXPECT_THROW(save_textured_mesh(m, uv, kPng, dir / "missing" / "map.obj"), InputError);
}

TEST(FieldPly, RoundTripsEveryProperty) {
  test::TempDir dir;
  const TriMesh m = geodesic_sphere(4);
  VertexFieldTable fields;
  fields.names = {"value", "time_to_goal_s", "slope_deg"};
  fields.values.resize(m.num_vertices(), 3);
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    const auto x = static_cast<double>(i);
    fields.values.row(i) << 0.001 * x, 3600.0 * x, std::sin(x);
  }
  save_ply_with_fields(m, fields, dir / "f.ply");
  VertexFieldTable back;
  const TriMesh n = load_ply_with_fields(dir / "f.ply", back);
  EXPECT_EQ(back.names, fields.names);
  EXPECT_EQ(n.faces, m.faces);
  EXPECT_TRUE(n.vertices.isApprox(m.vertices.cast<float>().cast<double>(), 0.0));
  EXPECT_TRUE(back.values.isApprox(fields.values.cast<float>().cast<double>(), 0.0));
  // Other tools read it too: assimp sees the same vertices and faces.
  const LoadedMesh loaded = load_mesh(dir / "f.ply", {Units::m});
  EXPECT_EQ(loaded.mesh.num_faces(), m.num_faces());
  // Bad names and sizes are refused; a truncated file is an error naming it.
  VertexFieldTable bad = fields;
  bad.names[0] = "bad name";
  EXPECT_THROW(save_ply_with_fields(m, bad, dir / "g.ply"), InputError);
  bad = fields;
  bad.values.conservativeResize(5, 3);
  EXPECT_THROW(save_ply_with_fields(m, bad, dir / "g.ply"), InputError);
  // Hostile or unusual headers: a count larger than the file, vertices without z, a face list
  // other than vertex_indices (skipped), CRLF line ends, an index out of range.
  auto ascii = [](const std::string& head, const std::string& body) { return "ply\nformat ascii 1.0\n" + head + "end_header\n" + body; };
  EXPECT_THROW(load_ply_with_fields(dir.write("huge.ply", ascii("element vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\n", "0 0 0\n")), back),
               InputError);
  EXPECT_THROW(load_ply_with_fields(dir.write("noz.ply", ascii("element vertex 1\nproperty float x\nproperty float y\n", "0 0\n")), back),
               InputError);
  EXPECT_THROW(load_ply_with_fields(dir.write("empty.ply", ascii("element vertex 3\n", "")), back), InputError);
  const std::string verts = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float t\n";
  const std::string faces = "element face 1\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\n";
  const TriMesh t = load_ply_with_fields(dir.write("tc.ply", ascii(verts + faces, "0 0 0 1\n1 0 0 2\n0 1 0 3\n3 0 1 2 6 0 0 1 0 0 1\n")), back);
  EXPECT_EQ(t.num_faces(), 1);
  ASSERT_EQ(back.names, std::vector<std::string>{"t"});
  EXPECT_EQ(back.values(2, 0), 3.0);
  std::string crlf = ascii(verts + faces, "0 0 0 1\n1 0 0 2\n0 1 0 3\n3 0 1 2 0\n");
  for (std::size_t p = crlf.find('\n'); p != std::string::npos; p = crlf.find('\n', p + 2)) crlf.replace(p, 1, "\r\n");
  EXPECT_EQ(load_ply_with_fields(dir.write("crlf.ply", crlf), back).num_faces(), 1);
  EXPECT_THROW(load_ply_with_fields(dir.write("idx.ply", ascii(verts + faces, "0 0 0 1\n1 0 0 2\n0 1 0 3\n3 0 1 7 0\n")), back), InputError);
  const std::string bytes = read_file(dir / "f.ply");
  const auto cut = dir.write("cut.ply", bytes.substr(0, bytes.size() / 2));
  try {
    load_ply_with_fields(cut, back);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.ply"), std::string::npos);
  }
}
