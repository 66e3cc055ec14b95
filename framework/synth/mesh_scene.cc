// A synth::Scene from any mesh file assimp reads: one object per node holding meshes.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <filesystem>

#include "framework/core/check.h"
#include "framework/synth/scene.h"

namespace ccgs::synth {

namespace {
void Collect(const aiScene* ai, const aiNode* node, const aiMatrix4x4& parent, bool y_up, std::uint64_t seed,
             Scene& scene) {
  const aiMatrix4x4 transform = parent * node->mTransformation;
  if (node->mNumMeshes > 0) {
    SceneObject o;
    o.id = static_cast<sdk::label_t>(scene.objects.size() + 1);
    o.class_name = node->mName.length > 0 ? node->mName.C_Str() : ("object_" + std::to_string(o.id));
    aiColor4D diffuse(0.6f, 0.6f, 0.6f, 1.0f);
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const aiMesh* mesh = ai->mMeshes[node->mMeshes[k]];
      if (k == 0 && mesh->mMaterialIndex < ai->mNumMaterials) {
        ai->mMaterials[mesh->mMaterialIndex]->Get(AI_MATKEY_COLOR_DIFFUSE, diffuse);
      }
      const std::uint32_t base = static_cast<std::uint32_t>(o.vertices.size() / 3);
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D p = transform * mesh->mVertices[v];
        if (y_up) {
          o.vertices.insert(o.vertices.end(), {p.x, -p.z, p.y});
        } else {
          o.vertices.insert(o.vertices.end(), {p.x, p.y, p.z});
        }
      }
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;  // points and lines after triangulation
        o.triangles.insert(o.triangles.end(), {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
      }
    }
    if (!o.triangles.empty()) {
      o.material.pattern = Material::Pattern::kNoise;
      o.material.base = {std::clamp(diffuse.r, 0.f, 1.f), std::clamp(diffuse.g, 0.f, 1.f), std::clamp(diffuse.b, 0.f, 1.f)};
      for (int c = 0; c < 3; ++c) o.material.accent[static_cast<std::size_t>(c)] = 0.6f * o.material.base[static_cast<std::size_t>(c)];
      o.material.seed = static_cast<std::uint32_t>(seed * 2654435761u + static_cast<std::uint64_t>(o.id));
      scene.objects.push_back(std::move(o));
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) Collect(ai, node->mChildren[c], transform, y_up, seed, scene);
}
}  // namespace

Scene LoadMeshScene(const std::string& path, std::uint64_t seed, bool y_up) {
  std::error_code ec;
  CCGS_CHECK_INPUT(std::filesystem::is_regular_file(path, ec), path << ": mesh file not found");
  Assimp::Importer importer;
  const aiScene* ai = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                                  aiProcess_SortByPType);
  CCGS_CHECK_INPUT(ai != nullptr && ai->mRootNode != nullptr,
                   path << ": cannot read mesh: " << importer.GetErrorString());
  Scene scene;
  Collect(ai, ai->mRootNode, aiMatrix4x4(), y_up, seed, scene);
  CCGS_CHECK_INPUT(!scene.objects.empty(), path << ": the file holds no triangle meshes");
  scene.UpdateBounds();
  const float cx = 0.5f * (scene.bounds_min[0] + scene.bounds_max[0]);
  const float cy = 0.5f * (scene.bounds_min[1] + scene.bounds_max[1]);
  const float extent = std::max({scene.bounds_max[0] - scene.bounds_min[0], scene.bounds_max[1] - scene.bounds_min[1],
                                 scene.bounds_max[2] - scene.bounds_min[2]});
  scene.light = {cx + 0.3f * extent, cy - 0.4f * extent, scene.bounds_max[2] + extent};
  scene.camera_inside = false;
  return scene;
}

}  // namespace ccgs::synth
