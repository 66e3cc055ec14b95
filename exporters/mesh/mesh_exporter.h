// Surface meshes per object for editing tools that don't read splats: the object's Gaussian
// centres, with normals along each Gaussian's shortest axis (oriented away from the object's
// centre), meshed by Open3D (screened Poisson, trimmed by density, or ball pivoting), with vertex
// colours from the Gaussians' diffuse colour. Files: object_<id>_mesh.<ext> (+ .mtl / .bin where
// the format has companions), and for glb / gltf also scene_mesh.<ext> with a node per object.
//   glb, gltf  ccgs's writer (mesh_gltf.h): +Y up like every glTF export, linear COLOR_0,
//              object id as _FEATURE_ID_0 (EXT_mesh_features), names in EXT_structural_metadata
//   ply        ccgs's writer: float xyz + normals, uchar sRGB colours, int label and scalar_label
//   obj, stl   assimp (OBJ colours as sRGB vertex colours, STL has no colours or ids)
// Every mesh format is in the glTF files' frame (exporters/common/frame.h): the world's up is +Y.
// FBX is not written (see AssimpFormat in mesh_exporter.cc). Open3D and assimp stay inside
// mesh_exporter.cc.
#pragma once

#include <filesystem>
#include <memory>

#include "exporters/common/exporter.h"
#include "exporters/common/frame.h"

namespace ccgs::exporters {

std::unique_ptr<Exporter> MakeMeshExporter();

// A triangle mesh as flat arrays (the exchange form between reconstruction and writing).
struct TriangleMesh {
  std::vector<float> vertices;           // [V * 3]
  std::vector<float> normals;            // [V * 3] or empty
  std::vector<std::uint8_t> colors;      // [V * 3] or empty; display (sRGB) values
  std::vector<std::uint32_t> triangles;  // [T * 3]
};

// Reconstructs the surface of one object; an empty mesh when it has too few surface samples.
TriangleMesh ReconstructObjectMesh(const sdk::GaussianField& field, const scene::ObjectNode& node,
                                   const MeshOptions& options);

// Writes `node`'s mesh in the format of `path`'s extension (glTF files in `frame`). Every file (the
// main one and its companions) lands atomically under its final name.
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh, const scene::ObjectNode& node,
               const scene::SceneGraph& scene, const ExportFrame& frame);

// Reads a mesh back through assimp (tests, tools): vertices and triangles only.
TriangleMesh ReadMesh(const std::filesystem::path& path);

}  // namespace ccgs::exporters
