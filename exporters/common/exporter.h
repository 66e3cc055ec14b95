// The exporter contract: an exporter turns a SceneGraph into files of one format (the whole scene
// and, when asked, one file per object) and says which files it wrote. Exporters read the scene
// graph only, never the optimiser. Registered by name and extension in exporters/registry.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::exporters {

// Surface meshes reconstructed from an object's Gaussians (exporters/mesh).
struct MeshOptions {
  std::string method = "poisson";  // "poisson" (Open3D screened Poisson) or "ball_pivoting"
  std::string extension = "obj";   // obj, fbx, gltf, glb, ply, stl: written through assimp
  int poisson_depth = 8;           // octree depth, 4..12
  double density_quantile = 0.05;  // Poisson: drop vertices whose density is below this quantile, [0, 1)
  float min_opacity = 0.1f;        // Gaussians fainter than this (after sigmoid) are not surface samples
  int min_points = 30;             // objects with fewer samples get no mesh (a warning says so)
  void Check() const;
};

struct ExportOptions {
  std::filesystem::path out_dir;  // created when missing; must be writable
  bool per_object = false;        // also one file per object (meshes are always per object)
  bool include_unlabelled = true; // whole-scene files include the unlabelled Gaussians
  std::string scene_name = "scene";  // stem of the whole-scene files
  bool gltf_y_up = true;  // glTF: convert OpenCV axes (y down, z forward) to glTF's +Y up (see gltf_exporter.h)
  MeshOptions mesh;
  void Check() const;  // throws ccgs::InputError naming the bad field
};

struct ExportedFile {
  std::string format;                     // exporter name: "ply", "glb", …
  std::filesystem::path path;             // as written
  sdk::label_t object = sdk::kNoObject;   // the object, or kNoObject for a whole-scene file
  bool whole_scene = false;
};

class Exporter {
 public:
  virtual ~Exporter() = default;
  virtual std::string name() const = 0;         // what --format takes: "ply", "glb", "pcd", "mesh" …
  virtual std::string description() const = 0;
  virtual std::vector<std::string> extensions() const = 0;  // without the dot: {"glb"}
  // Writes into options.out_dir (which exists); every file atomically.
  virtual std::vector<ExportedFile> Export(const scene::SceneGraph& scene, const ExportOptions& options) const = 0;
};

// Shared by the exporters, so every format names and selects the same things.
// "object_<id>": stem of an object's files (class names stay in objects.json, out of file names).
std::string ObjectStem(sdk::label_t id);
// Gaussians of the whole-scene file, in field order (the unlabelled ones when options say so).
std::vector<std::uint32_t> SceneIndices(const scene::SceneGraph& scene, const ExportOptions& options);
// Nodes of the whole-scene file: every object, then the unlabelled node when included and non-empty.
std::vector<const scene::ObjectNode*> SceneNodes(const scene::SceneGraph& scene, const ExportOptions& options);

// Calls write(node) for every object in parallel (core::ParallelFor) and returns the files in
// object order; the first exception is rethrown.
std::vector<ExportedFile> ForEachObject(const scene::SceneGraph& scene,
                                        const std::function<ExportedFile(const scene::ObjectNode&)>& write);

inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }
// Diffuse colour of an SH DC term (0.5 + C0 * dc), clamped and quantised to 0..255.
std::array<std::uint8_t, 3> DcToRgb8(const float* dc);

}  // namespace ccgs::exporters
