// What `ccgs view` shows: a field (from a result folder or a field file) held in a SceneGraph, the
// dataset's camera poses as viewpoints, and the exports that exist for each object. It hands the
// field to the page in chunks (each a 3DGS PLY, which the splat renderer parses with its SH) in a
// fixed scattered order, so the first chunk already covers the whole scene and a large field
// appears at once and fills in; and it applies the page's edits through the scene graph.
#pragma once

#include <cstdint>
#include <array>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "framework/scene/field_ply.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::viewer {

struct ViewerSceneOptions {
  // A result folder (holding field.ply, or segmented_cloud.ply when no field was trained) or a
  // field / labelled point cloud PLY.
  std::filesystem::path input;
  // The dataset whose camera poses become viewpoints; empty: the one summary.json names, if any.
  std::filesystem::path dataset;
  // Where "save" writes the edited field; empty: field_edited.ply beside the field.
  std::filesystem::path save_path;
  // Gaussians per chunk: the first holds first_chunk_size, each next one twice as many as the one
  // before, up to chunk_size, so something shows after a small download and a large field still
  // travels in few requests.
  std::size_t chunk_size = 65536;
  std::size_t first_chunk_size = 8192;
  float point_scale = 0.01f;       // Gaussian size when the input is a point cloud
  // The world's up axis (`ccgs view --up`); unset: the field sidecar's, else OpenCV's -y.
  std::optional<scene::Vec3d> up;
  // The colour behind the field in the page (`ccgs view --background`): the one it was trained
  // over, so its partly transparent pixels look as they did in training.
  std::array<float, 3> background = {0, 0, 0};
};

class ViewerScene {
 public:
  // Throws ccgs::InputError naming the file when the input cannot be read.
  explicit ViewerScene(const ViewerSceneOptions& options);

  // The folder whose files may be served: the result folder, or the field file's folder.
  const std::filesystem::path& root() const { return root_; }
  // Whether `relative` (below root()) may be served: anything in a result folder; for a field
  // file given alone only that file, its sidecar and the files an objects.json beside it lists,
  // so pointing the viewer at ~/field.ply does not serve the rest of ~.
  bool MayServe(const std::filesystem::path& relative) const;
  const std::filesystem::path& field_path() const { return field_path_; }
  const std::filesystem::path& save_path() const { return save_path_; }

  // {field, version, gaussians, sh_degree, chunk_size, chunks, objects: [{id, name, class, color,
  //  gaussians, bbox: {min, max}, files: [{format, path}]}], scene_files, cameras: [{name, width,
  //  height, fx, fy, cx, cy, cam_to_world}], dataset, save_path, up: {axis, vector, source}}. File paths are relative to root().
  nlohmann::json Describe() const;

  // Chunk k (0 <= k < chunk count) of the current field as a 3DGS PLY, in the served order.
  std::string ChunkPly(std::size_t k) const;
  // The same chunk's Gaussians for picking: per Gaussian x y z (float32), pick radius (float32,
  // two standard deviations along the widest axis; 0 for Gaussians too faint to pick) and label
  // (int32), little endian, 20 bytes each.
  std::string ChunkPoints(std::size_t k) const;
  std::size_t chunk_count() const;
  // The run's progress log: that of a run still writing this folder (its staging folder beside
  // it, .NAME.staging-PID, the newest when several) or else the folder's own progress.jsonl.
  std::filesystem::path ProgressPath() const;
  // Bumped by every edit, so the page can tell a stale chunk from a fresh one.
  int version() const;

  // Applies {"clean": true, "merge": [{"id": kept, "merged": id}...], "split": [id...],
  // "rename": [{"id": id, "name": "…"}...], "remove": [id...], "move": [{"id": id, "offset":
  // [dx, dy, dz]}...]} through the scene graph, in that order. Throws ccgs::InputError for an
  // unknown id or a malformed request, before anything changes.
  nlohmann::json Edit(const nlohmann::json& request);
  // Writes the (edited) field atomically to save_path(); returns the path written.
  std::filesystem::path Save() const;

 private:
  void ObjectEdits(const nlohmann::json& request, nlohmann::json& done);
  std::vector<std::uint32_t> ChunkIndices(std::size_t k) const;
  std::string EncodeChunkPly(std::size_t k) const;
  std::string EncodeChunkPoints(std::size_t k) const;
  std::size_t chunk_count_unlocked() const { return chunk_offsets_.size() - 1; }
  // Recomputes the served order and chunks, and encodes the first chunk (mutex_ held or not yet
  // shared).
  void Reorder();

  std::filesystem::path root_, field_path_, save_path_, dataset_path_;
  std::size_t chunk_size_, first_chunk_size_;
  std::array<float, 3> background_;
  std::vector<std::size_t> chunk_offsets_;  // chunk k = served positions [offsets[k], offsets[k + 1])
  scene::FieldMetadata metadata_;
  std::optional<scene::SceneGraph> graph_;
  std::vector<std::uint32_t> order_;  // served position -> Gaussian index
  std::string first_chunk_ply_, first_chunk_points_;  // chunk 0, encoded by Reorder()
  nlohmann::json cameras_ = nlohmann::json::array();
  nlohmann::json object_files_ = nlohmann::json::object();  // id -> [{format, path}]
  nlohmann::json scene_files_ = nlohmann::json::array();
  bool whole_folder_ = true;                       // the input was a result folder
  std::vector<std::string> servable_;              // otherwise: these paths relative to root_
  int version_ = 0;
  mutable std::mutex mutex_;  // the server answers requests on several threads
};

}  // namespace ccgs::viewer
