// Surface meshes as glTF, written by ccgs (not assimp) so they follow the one frame convention of
// every glTF export (common/frame.h), carry linear vertex colours (COLOR_0 is linear by the glTF
// spec) and the object id on every vertex (_FEATURE_ID_0 + EXT_mesh_features, names in an
// EXT_structural_metadata table), and declare only the extensions they use.
#pragma once

#include <filesystem>
#include <vector>

#include "exporters/common/frame.h"
#include "exporters/mesh/mesh_exporter.h"

namespace ccgs::exporters {

struct ObjectMesh {
  const scene::ObjectNode* node;
  const TriangleMesh* mesh;
};

// One glTF file (GLB when `binary`) with a node per object (name, id and class in extras), each
// with one triangle primitive: POSITION, NORMAL, COLOR_0 (VEC3 float, linear), _FEATURE_ID_0
// (float object id), UNSIGNED_INT indices, and a shared matte material.
void WriteMeshGltf(const std::filesystem::path& path, const scene::SceneGraph& scene,
                   const std::vector<ObjectMesh>& meshes, const ExportFrame& frame, bool binary);

}  // namespace ccgs::exporters
