// The exporter contract: an exporter turns a SceneGraph into files of one format (the whole scene
// and, when asked, one file per object) and says which files it wrote. Exporters read the scene
// graph only, never the optimiser. Registered by name and extension in exporters/registry.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::exporters {

// Surface meshes reconstructed from an object's Gaussians (exporters/mesh).
struct MeshOptions {
  std::string method = "poisson";  // "poisson" (Open3D screened Poisson) or "ball_pivoting"
  std::string extension = "obj";   // glb, gltf, obj, ply, stl (exporters/mesh)
  int poisson_depth = 8;           // largest octree depth, 4..12 (each object's depth follows its size and spacing)
  double density_quantile = 0.05;  // Poisson: drop vertices whose density is below this quantile, [0, 1)
  float min_opacity = 0.1f;        // Gaussians fainter than this (after sigmoid) are not surface samples
  int min_points = 30;             // objects with fewer samples get no mesh (a warning says so)
  // An object whose samples' thickness (smallest principal standard deviation) is at most this
  // share of their width (the middle one) gets a plane patch instead of a closed surface; 0: never.
  double flat_ratio = 0.12;
  // Poisson surface farther than this (field units) outside the samples' box is cut off; < 0: kept.
  double max_overhang = 0.02;
  void Check() const;
};

struct ExportOptions {
  std::filesystem::path out_dir;  // created when missing; must be writable
  bool per_object = false;        // also one file per object (meshes are always per object)
  bool include_unlabelled = true; // whole-scene files include the unlabelled Gaussians
  std::string scene_name = "scene";  // stem of the whole-scene files
  bool gltf_y_up = true;  // glTF (splats and meshes): convert the field's axes to glTF's +Y up (common/frame.h)
  MeshOptions mesh;
  void Check() const;  // throws ccgs::InputError naming the bad field
};

// Where an object's Gaussians are in a whole-scene file that holds them grouped by object (the
// formats with no room for a per-Gaussian id: spz, sog): Gaussians first .. first + count - 1.
struct ObjectRange {
  sdk::label_t object = sdk::kNoObject;
  std::size_t first = 0, count = 0;
};

struct ExportedFile {
  ExportedFile() = default;
  ExportedFile(std::string format_, std::filesystem::path path_, sdk::label_t object_, bool whole_scene_)
      : format(std::move(format_)), path(std::move(path_)), object(object_), whole_scene(whole_scene_) {}
  std::string format;                     // exporter name: "ply", "glb", …
  std::filesystem::path path;             // as written
  sdk::label_t object = sdk::kNoObject;   // the object, or kNoObject for a whole-scene file
  bool whole_scene = false;
  std::vector<ObjectRange> ranges;        // whole-scene files grouped by object; empty otherwise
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

// Writes Gaussians `indices` of a field, in that order, as one file.
using GaussianWriter =
    std::function<void(const std::filesystem::path&, const sdk::GaussianField&, std::span<const std::uint32_t>)>;
// The export of a format with no room for a per-Gaussian id (spz, sog): <scene_name>.<extension>
// with the Gaussians grouped by node (SceneNodes order), each node's range recorded, and with
// options.per_object object_<id>.<extension> per object.
std::vector<ExportedFile> ExportGroupedByObject(const scene::SceneGraph& scene, const ExportOptions& options,
                                                const std::string& format, const std::string& extension,
                                                const GaussianWriter& write);

inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// Colour transfer, in one place. A Gaussian's diffuse colour is its SH DC term, 0.5 + C0 * dc,
// in the display (sRGB-encoded) space 3DGS fields are trained in. Formats whose colours are 8-bit
// display values (PLY, PCD, OBJ/PLY meshes, SPZ, SOG) store it as is; glTF's COLOR_0 is linear
// by specification, so glTF files store SrgbToLinear of it (the IEC 61966-2-1 curve), and a
// glTF viewer that re-encodes for the screen shows the same colour as the PLY.
float DcToSrgb(float dc);  // 0.5 + C0 * dc, clamped to [0, 1]
// Diffuse colour of an SH DC term [3], clamped and quantised to 0..255 (display space).
std::array<std::uint8_t, 3> DcToRgb8(const float* dc);
float SrgbToLinear(float srgb);  // [0, 1] -> [0, 1]
float LinearToSrgb(float linear);

}  // namespace ccgs::exporters
