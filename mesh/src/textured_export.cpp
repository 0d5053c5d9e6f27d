#include "hopnav/mesh/textured_export.hpp"

#include <assimp/Exporter.hpp>
#include <assimp/material.h>
#include <assimp/scene.h>

#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <system_error>
#include <utility>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"

namespace hopnav::mesh {

UvMesh split_by_uv(const TriMesh& mesh, const Eigen::MatrixX2d& corner_uv) {
  if (corner_uv.rows() != 3 * mesh.num_faces()) {
    throw InputError("texture atlas", "needs one uv per face corner (" + std::to_string(3 * mesh.num_faces()) + "), got " +
                                          std::to_string(corner_uv.rows()));
  }
  if (!corner_uv.allFinite()) throw InputError("texture atlas", "non-finite uv");
  // Key: (vertex, exact uv bits); the same corner uv on both sides of a face pair is one vertex.
  std::map<std::tuple<std::int32_t, double, double>, std::int32_t> index;
  UvMesh out;
  out.faces.resize(mesh.num_faces(), 3);
  std::vector<std::int32_t> source;
  std::vector<Eigen::Vector2d> uv;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t v = mesh.faces(f, k);
      const Eigen::Vector2d t = corner_uv.row(3 * f + k);
      const auto [it, added] = index.try_emplace({v, t.x(), t.y()}, static_cast<std::int32_t>(source.size()));
      if (added) {
        source.push_back(v);
        uv.push_back(t);
      }
      out.faces(f, k) = it->second;
    }
  }
  const auto n = static_cast<Eigen::Index>(source.size());
  out.positions.resize(n, 3);
  out.uv.resize(n, 2);
  out.source_vertex.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    out.source_vertex(i) = source[static_cast<std::size_t>(i)];
    out.positions.row(i) = mesh.vertices.row(source[static_cast<std::size_t>(i)]);
    out.uv.row(i) = uv[static_cast<std::size_t>(i)].transpose();
  }
  return out;
}

namespace {

/// An aiScene of one textured mesh with smooth normals; the scene owns everything (aiScene's
/// destructor frees its arrays).
std::unique_ptr<aiScene> textured_scene(const UvMesh& m, const Points3& normals, const std::string& texture_path, const std::string& png,
                                        bool embed) {
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode();
  scene->mRootNode->mName = aiString("hopnav_body");
  auto* material = new aiMaterial();
  const aiString name("hopnav_value_map");
  material->AddProperty(&name, AI_MATKEY_NAME);
  const aiColor3D white(1.0f, 1.0f, 1.0f);
  material->AddProperty(&white, 1, AI_MATKEY_COLOR_DIFFUSE);
  const aiString texture(embed ? std::string("*0") : texture_path);
  material->AddProperty(&texture, AI_MATKEY_TEXTURE_DIFFUSE(0));
  scene->mMaterials = new aiMaterial*[1]{material};
  scene->mNumMaterials = 1;
  if (embed) {
    auto* t = new aiTexture();
    t->mWidth = static_cast<unsigned>(png.size());  // compressed: mWidth is the byte count
    t->mHeight = 0;
    std::strncpy(t->achFormatHint, "png", sizeof t->achFormatHint - 1);
    t->pcData = new aiTexel[(png.size() + sizeof(aiTexel) - 1) / sizeof(aiTexel)];
    std::memcpy(t->pcData, png.data(), png.size());
    scene->mTextures = new aiTexture*[1]{t};
    scene->mNumTextures = 1;
  }
  scene->mMeshes = new aiMesh*[1]{new aiMesh()};
  scene->mNumMeshes = 1;
  scene->mRootNode->mMeshes = new unsigned[1]{0};
  scene->mRootNode->mNumMeshes = 1;
  aiMesh* a = scene->mMeshes[0];
  a->mName = aiString("body");
  a->mMaterialIndex = 0;
  a->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  const auto nv = static_cast<unsigned>(m.positions.rows());
  a->mNumVertices = nv;
  a->mVertices = new aiVector3D[nv];
  a->mNormals = new aiVector3D[nv];
  a->mTextureCoords[0] = new aiVector3D[nv];
  a->mNumUVComponents[0] = 2;
  for (unsigned i = 0; i < nv; ++i) {
    // The original mesh's normal: no crease where the seam splits a vertex.
    const Eigen::Vector3d n = normals.row(m.source_vertex(i));
    a->mVertices[i] = aiVector3D(static_cast<ai_real>(m.positions(i, 0)), static_cast<ai_real>(m.positions(i, 1)),
                                 static_cast<ai_real>(m.positions(i, 2)));
    a->mNormals[i] = aiVector3D(static_cast<ai_real>(n.x()), static_cast<ai_real>(n.y()), static_cast<ai_real>(n.z()));
    a->mTextureCoords[0][i] = aiVector3D(static_cast<ai_real>(m.uv(i, 0)), static_cast<ai_real>(m.uv(i, 1)), 0.0f);
  }
  a->mNumFaces = static_cast<unsigned>(m.faces.rows());
  a->mFaces = new aiFace[a->mNumFaces];
  for (unsigned f = 0; f < a->mNumFaces; ++f) {
    a->mFaces[f].mNumIndices = 3;
    a->mFaces[f].mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k) a->mFaces[f].mIndices[k] = static_cast<unsigned>(m.faces(f, k));
  }
  return scene;
}

}  // namespace

std::vector<std::filesystem::path> save_textured_mesh(const TriMesh& mesh, const Eigen::MatrixX2d& corner_uv, const std::string& png,
                                                      const std::filesystem::path& path) {
  const std::string ext = core::lower_extension(path);
  if (ext != "glb" && ext != "obj") throw InputError(path.string(), "textured meshes are written as .glb or .obj");
  const UvMesh m = split_by_uv(mesh, corner_uv);
  const Points3 normals = area_weighted_vertex_normals(mesh);
  Assimp::Exporter exporter;
  if (ext == "glb") {
    const auto scene = textured_scene(m, normals, "", png, true);
    const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), "glb2");
    if (blob == nullptr) throw InternalError(path.string() + ": assimp glTF export failed: " + exporter.GetErrorString());
    core::write_file_atomically(path, std::string_view(static_cast<const char*>(blob->data), blob->size));
    return {path};
  }
  // OBJ: assimp writes the .obj and its .mtl side by side; export into a fresh folder beside the
  // destination with the final names, then move each finished file into place.
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const std::string stem = path.stem().string();
  std::filesystem::path staging;
  std::random_device rd;
  std::error_code ec;
  for (int attempt = 0; attempt < 100; ++attempt) {
    staging = folder / ("." + stem + ".export-" + std::to_string(rd()));
    if (std::filesystem::create_directory(staging, ec)) break;
    staging.clear();
  }
  if (staging.empty()) throw InputError(path.string(), "cannot create a staging folder beside it: " + ec.message());
  struct Cleanup {
    std::filesystem::path dir;
    ~Cleanup() {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  } cleanup{staging};
  const std::string png_name = stem + ".png";
  const auto scene = textured_scene(m, normals, png_name, png, false);
  const std::filesystem::path staged_obj = staging / path.filename();
  if (exporter.Export(scene.get(), "obj", staged_obj.string()) != AI_SUCCESS) {
    throw InternalError(path.string() + ": assimp OBJ export failed: " + exporter.GetErrorString());
  }
  core::write_file_atomically(staging / png_name, png);
  std::vector<std::filesystem::path> written;
  for (const std::string& name : {png_name, stem + ".mtl", path.filename().string()}) {
    const std::filesystem::path from = staging / name, to = folder / name;
    if (!std::filesystem::exists(from)) throw InternalError(path.string() + ": assimp did not write " + name);
    std::filesystem::rename(from, to, ec);
    if (ec) throw InputError(to.string(), "cannot write: " + ec.message());
    written.push_back(to);
  }
  return written;
}

}  // namespace hopnav::mesh
