#include "assimp_io.hpp"

#include <assimp/BaseImporter.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <memory>
#include <set>

#include "hopnav/core/error.hpp"

namespace hopnav::mesh::detail {

TriMesh read_with_assimp(const std::filesystem::path& path, const std::string& ext,
                         std::vector<std::string>& notes, bool& points_only) {
  Assimp::Importer importer;
  // assimp falls back to every importer whose signature check accepts the content when the
  // extension's importer declines: keep only the importers of this extension.
  for (std::size_t i = importer.GetImporterCount(); i-- > 0;) {
    Assimp::BaseImporter* candidate = importer.GetImporter(i);
    std::set<std::string> extensions;
    candidate->GetExtensionList(extensions);
    if (extensions.count(ext) == 0) {
      importer.UnregisterLoader(candidate);
      delete candidate;  // no longer owned by the importer
    }
  }
  // No joining or cleaning here: hopnav welds and validates itself so that it can report what
  // it changed. ValidateDataStructure rejects out-of-range indices.
  const unsigned flags = aiProcess_Triangulate | aiProcess_PreTransformVertices |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path.string(), flags);
  if (scene == nullptr) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "assimp could not read it";
    throw InputError(path.string(), "cannot read: " + why);
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0) {
    throw InputError(path.string(), "the file holds no complete mesh");
  }
  Eigen::Index nv = 0;
  Eigen::Index nf = 0;
  Eigen::Index points = 0;
  for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
    const aiMesh* m = scene->mMeshes[k];
    nv += m->mNumVertices;
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      if (m->mFaces[f].mNumIndices == 3) ++nf;
    }
    if ((m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) points += m->mNumVertices;
  }
  points_only = nf == 0 && nv > 0;
  TriMesh mesh;
  mesh.vertices.resize(nv, 3);
  mesh.faces.resize(nf, 3);
  Eigen::Index vbase = 0;
  Eigen::Index face = 0;
  Eigen::Index skipped = 0;
  for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
    const aiMesh* m = scene->mMeshes[k];
    for (unsigned i = 0; i < m->mNumVertices; ++i) {
      const aiVector3D& p = m->mVertices[i];
      mesh.vertices.row(vbase + i) << p.x, p.y, p.z;
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& af = m->mFaces[f];
      if (af.mNumIndices != 3) {
        ++skipped;
        continue;
      }
      for (int c = 0; c < 3; ++c) {
        const unsigned idx = af.mIndices[c];
        if (idx >= m->mNumVertices) {
          throw InputError(path.string(), "face " + std::to_string(face) + ": vertex index " +
                                              std::to_string(idx) + " out of range");
        }
        mesh.faces(face, c) = static_cast<std::int32_t>(vbase + idx);
      }
      ++face;
    }
    vbase += m->mNumVertices;
  }
  if (scene->mNumMeshes > 1) notes.push_back("joined " + std::to_string(scene->mNumMeshes) + " meshes");
  if (skipped > 0) notes.push_back("skipped " + std::to_string(skipped) + " point/line primitives");
  (void)points;
  return mesh;
}

std::string encode_with_assimp(const TriMesh& mesh, const std::string& format_id,
                               const std::string& destination) {
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode();
  scene->mMaterials = new aiMaterial*[1]{new aiMaterial()};
  scene->mNumMaterials = 1;
  scene->mMeshes = new aiMesh*[1]{new aiMesh()};
  scene->mNumMeshes = 1;
  scene->mRootNode->mMeshes = new unsigned[1]{0};
  scene->mRootNode->mNumMeshes = 1;
  aiMesh* m = scene->mMeshes[0];
  m->mMaterialIndex = 0;
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mNumVertices = static_cast<unsigned>(mesh.num_vertices());
  m->mVertices = new aiVector3D[m->mNumVertices];
  for (unsigned i = 0; i < m->mNumVertices; ++i) {
    m->mVertices[i] = aiVector3D(static_cast<ai_real>(mesh.vertices(i, 0)),
                                 static_cast<ai_real>(mesh.vertices(i, 1)),
                                 static_cast<ai_real>(mesh.vertices(i, 2)));
  }
  m->mNumFaces = static_cast<unsigned>(mesh.num_faces());
  m->mFaces = new aiFace[m->mNumFaces];
  for (unsigned f = 0; f < m->mNumFaces; ++f) {
    m->mFaces[f].mNumIndices = 3;
    m->mFaces[f].mIndices = new unsigned[3];
    for (int c = 0; c < 3; ++c) m->mFaces[f].mIndices[c] = static_cast<unsigned>(mesh.faces(f, c));
  }
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), format_id);
  if (blob == nullptr) {
    throw InternalError(destination + ": assimp export failed: " + exporter.GetErrorString());
  }
  return std::string(static_cast<const char*>(blob->data), blob->size);
}

}  // namespace hopnav::mesh::detail
