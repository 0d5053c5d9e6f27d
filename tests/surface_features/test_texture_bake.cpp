// Baked value maps: texels carry the field where the atlas puts it, through the glTF round trip.
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/textured_export.hpp"
#include "hopnav/surface_features/parametrization.hpp"
#include "hopnav/surface_features/texture_bake.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::surface_features;

namespace {

struct Atlas {
  mesh::TriMesh mesh;
  Parametrization p;
  Eigen::VectorXd field;  ///< x coordinate: linear, so exact under barycentric interpolation
};

const Atlas& atlas() {
  static const Atlas a = [] {
    Atlas s;
    s.mesh = mesh::geodesic_sphere(8);
    s.mesh.vertices *= 50.0;
    s.p = parametrize(s.mesh);
    s.field = s.mesh.vertices.col(0);
    return s;
  }();
  return a;
}

/// Barycentric weights of point c in the 2D triangle (a0, a1, a2).
Eigen::Vector3d weights(const Eigen::Vector2d& c, const Eigen::Vector2d a[3]) {
  auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
  const double area = cross(a[1] - a[0], a[2] - a[0]);
  return {cross(a[1] - c, a[2] - c) / area, cross(a[2] - c, a[0] - c) / area, cross(a[0] - c, a[1] - c) / area};
}

}  // namespace

TEST(TextureBake, TexelsHoldTheFieldAtTheirUv) {
  const Atlas& a = atlas();
  const int w = 512, h = 384;
  const Texels t = bake_field(a.mesh, a.p.corner_uv, a.field, w, h, 0);
  int checked = 0;
  for (Eigen::Index f = 0; f < a.mesh.num_faces(); ++f) {
    Eigen::Vector2d px[3];
    for (int k = 0; k < 3; ++k) px[k] = {a.p.corner_uv(3 * f + k, 0) * w, (1.0 - a.p.corner_uv(3 * f + k, 1)) * h};
    const Eigen::Vector2d centroid = (px[0] + px[1] + px[2]) / 3.0;
    const int x = static_cast<int>(centroid.x()), y = static_cast<int>(centroid.y());
    const Eigen::Vector3d wts = weights({x + 0.5, y + 0.5}, px);
    if (wts.minCoeff() < 0.01) continue;  // texel centre not well inside this face
    const double expected = wts(0) * a.field(a.mesh.faces(f, 0)) + wts(1) * a.field(a.mesh.faces(f, 1)) + wts(2) * a.field(a.mesh.faces(f, 2));
    ASSERT_NEAR(t(y, x), expected, 1e-4) << "face " << f;
    ++checked;
  }
  EXPECT_GT(checked, a.mesh.num_faces() / 4);
  // Uncovered texels are NaN without padding and mostly filled near coverage with it.
  const long empty = (t.array() != t.array()).count();
  EXPECT_GT(empty, 0);
  const Texels padded = bake_field(a.mesh, a.p.corner_uv, a.field, w, h, 3);
  EXPECT_LT((padded.array() != padded.array()).count(), empty);
  EXPECT_THROW(bake_field(a.mesh, a.p.corner_uv, Eigen::VectorXd::Zero(3), w, h), InputError);
  EXPECT_THROW(bake_field(a.mesh, a.p.corner_uv, a.field, 0, h), InputError);
}

TEST(TextureBake, ExportedGlbTexturePixelsCarryTheFieldColour) {
  const Atlas& a = atlas();
  test::TempDir dir;
  const int size = 512;
  const viz::ColourRange range{-50.0, 50.0};
  const Texels t = bake_field(a.mesh, a.p.corner_uv, a.field, size, size);
  const std::string png = viz::encode_png(colour_texels(t, viz::Colormap::viridis, range));
  mesh::save_textured_mesh(a.mesh, a.p.corner_uv, png, dir / "map.glb");
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile((dir / "map.glb").string(), aiProcess_ValidateDataStructure);
  ASSERT_NE(s, nullptr) << importer.GetErrorString();
  ASSERT_EQ(s->mNumTextures, 1u);
  const aiTexture* tex = s->mTextures[0];
  const viz::Image image =
      viz::read_png(dir.write("texture.png", std::string(reinterpret_cast<const char*>(tex->pcData), tex->mWidth)));
  ASSERT_EQ(image.width, size);
  const aiMesh* m = s->mMeshes[0];
  ASSERT_TRUE(m->HasTextureCoords(0));
  int checked = 0;
  for (unsigned f = 0; f < m->mNumFaces; ++f) {
    Eigen::Vector2d px[3];
    double x_m[3];
    for (int k = 0; k < 3; ++k) {
      const unsigned i = m->mFaces[f].mIndices[k];
      px[k] = {m->mTextureCoords[0][i].x * size, (1.0 - m->mTextureCoords[0][i].y) * size};
      x_m[k] = m->mVertices[i].x;
    }
    const Eigen::Vector2d centroid = (px[0] + px[1] + px[2]) / 3.0;
    const int x = static_cast<int>(centroid.x()), y = static_cast<int>(centroid.y());
    const Eigen::Vector3d wts = weights({x + 0.5, y + 0.5}, px);
    if (wts.minCoeff() < 0.01) continue;
    const double value = wts(0) * x_m[0] + wts(1) * x_m[1] + wts(2) * x_m[2];
    const viz::Rgb expected = viz::colour_at(viz::Colormap::viridis, range.place(value));
    const viz::Rgb got = image.get(x, y);
    ASSERT_LT((got - expected).cwiseAbs().maxCoeff(), 1.5f / 255.0f) << "face " << f << " value " << value;
    ++checked;
  }
  EXPECT_GT(checked, 200);
}
