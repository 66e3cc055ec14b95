// Surface meshes per object for editing tools that don't read splats: the object's Gaussian
// centres, with normals along each Gaussian's shortest axis (oriented away from the object's
// centre), meshed by Open3D (screened Poisson, trimmed by density, or ball pivoting) and written
// through assimp in the format the extension names (obj, fbx, gltf, glb, ply, stl), with vertex
// colours from the Gaussians' diffuse colour. FBX is written as ASCII FBX (assimp 5.2's binary FBX
// writer is broken). Files: object_<id>_mesh.<ext> (+ .mtl / .bin where the
// format has companions). Open3D and assimp stay inside mesh_exporter.cc.
#pragma once

#include <filesystem>
#include <memory>

#include "exporters/common/exporter.h"

namespace ccgs::exporters {

std::unique_ptr<Exporter> MakeMeshExporter();

// A triangle mesh as flat arrays (the exchange form between reconstruction and writing).
struct TriangleMesh {
  std::vector<float> vertices;           // [V * 3]
  std::vector<float> normals;            // [V * 3] or empty
  std::vector<std::uint8_t> colors;      // [V * 3] or empty
  std::vector<std::uint32_t> triangles;  // [T * 3]
};

// Reconstructs the surface of one object; an empty mesh when it has too few surface samples.
TriangleMesh ReconstructObjectMesh(const sdk::GaussianField& field, const scene::ObjectNode& node,
                                   const MeshOptions& options);

// Writes through assimp in the format of `path`'s extension. Every file (the main one and its
// companions) lands atomically under its final name.
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh, const std::string& name);

// Reads a mesh back through assimp (tests, tools): vertices and triangles only.
TriangleMesh ReadMesh(const std::filesystem::path& path);

}  // namespace ccgs::exporters
