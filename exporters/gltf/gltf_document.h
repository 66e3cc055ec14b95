// What every glTF file ccgs writes shares: the binary layout (buffer views and accessors in one
// buffer), the container (GLB, or .gltf + .bin) written atomically, and the object ids in the form
// Cesium / 3D Tiles readers use: a `_FEATURE_ID_0` vertex attribute referenced by
// EXT_mesh_features, and a property table (EXT_structural_metadata) whose row i names object i
// (row 0 = unlabelled, the null feature id).
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "framework/scene/scene_graph.h"

namespace ccgs::exporters::gltf {

constexpr int kFloat = 5126;
constexpr int kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;
constexpr const char* kFeatureIdAttribute = "_FEATURE_ID_0";
constexpr const char* kMeshFeatures = "EXT_mesh_features";
constexpr const char* kStructuralMetadata = "EXT_structural_metadata";

// Buffer views in one buffer, each starting on an 8-byte boundary (EXT_structural_metadata asks
// for 8; vertex data needs 4). A view's bytes either come from a blob held here (small data:
// meshes, property tables) or are streamed by the caller at offset(view) (large splat data).
class BinaryLayout {
 public:
  // A view of `length` bytes the caller writes; returns its index. target 0 leaves it unset.
  std::size_t AddView(std::size_t length, int target = 0);
  // A view whose bytes are `bytes`.
  std::size_t AddBlob(std::string bytes, int target = 0);
  // An accessor over a new streamed view (count elements of `type`, e.g. "VEC3"); returns its index.
  std::size_t AddAccessor(std::size_t count, int component_type, const char* type, int target = kArrayBuffer);
  // An accessor over a new blob.
  std::size_t AddBlobAccessor(std::string bytes, std::size_t count, int component_type, const char* type,
                              int target = kArrayBuffer);

  std::size_t offset(std::size_t view) const { return views_[view]["byteOffset"].get<std::size_t>(); }
  std::size_t length() const { return end_; }
  nlohmann::json& accessor(std::size_t index) { return accessors_[index]; }
  const nlohmann::json& views() const { return views_; }
  const nlohmann::json& accessors() const { return accessors_; }
  // Writes every blob at its offset, `start` being the stream position of byte 0 of the buffer.
  void WriteBlobs(std::ostream& out, std::streamoff start) const;

 private:
  nlohmann::json views_ = nlohmann::json::array(), accessors_ = nlohmann::json::array();
  std::vector<std::pair<std::size_t, std::string>> blobs_;  // (view, bytes)
  std::size_t end_ = 0;
};

// Bytes of a value array (float, uint32 …) for a blob.
template <typename T>
std::string Bytes(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// Completes `doc` (asset, bufferViews, accessors, buffers) and writes it to `path`: GLB when
// `binary`, else `path` (.gltf) + `path` with extension .bin. `write_streamed(out, start)` writes
// the streamed views (seeking within the buffer, byte 0 at `start`); the blobs are written after
// it. Throws ccgs::InputError when a GLB would pass its 4 GiB limit.
void WriteGltf(const std::filesystem::path& path, nlohmann::json doc, const BinaryLayout& layout, bool binary,
               const std::function<void(std::ostream&, std::streamoff)>& write_streamed = {});

// The EXT_mesh_features object of a primitive whose `_FEATURE_ID_0` holds object ids, `objects`
// distinct ones (the unlabelled id 0 is the null feature id).
nlohmann::json MeshFeatures(std::size_t objects);

// Adds EXT_structural_metadata to `doc`: the schema (class "object": name, class name) and one
// property table with a row per id 0..max id of the scene (rows of ids not in the scene are empty).
// Adds both extensions to extensionsUsed.
void AddObjectTable(nlohmann::json& doc, BinaryLayout& layout, const scene::SceneGraph& scene);

}  // namespace ccgs::exporters::gltf
