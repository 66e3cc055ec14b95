// Posed image sequences on disk behind one interface: the layout (Replica as rendered by
// Semantic-NeRF, a ScanNet SensReader export, a COLMAP model, a nerfstudio transforms.json) is
// detected from the folder; distorted perspective cameras are undistorted on load (undistort.h).
// Frames come out as sdk::Frame (RGB, optional depth in metres, pinhole intrinsics at the working
// resolution, camera-to-world pose in OpenCV axes) and ground truth is offered where the dataset
// has it.
//
//   io::DatasetOptions options;
//   options.path = "scene/";
//   options.width = 320, options.height = 240;   // intrinsics scaled to match
//   std::unique_ptr<io::Dataset> dataset = io::OpenDataset(options);
//   std::vector<sdk::Frame> train = dataset->LoadFrames(io::Split::kTrain);
//
// Every problem with the files throws ccgs::InputError naming the file.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::io {

// The smallest frame (and working size) a run accepts, in pixels per side: a single row or
// column has no neighbouring pixel (no image gradient, no structure, no neighbourhood to match).
inline constexpr int kMinFrameSide = 2;

struct DatasetOptions {
  std::string path;    // the sequence folder (or a folder holding exactly one such sequence)
  int stride = 1;      // take every stride-th frame of the folder
  int max_frames = 0;  // at most this many frames after the stride; 0 = all
  // Working resolution (both 0 = native). Images, masks and depth are resized, intrinsics scaled.
  int width = 0, height = 0;
  // Hold out every test_every-th frame (frame i is a test frame when i % test_every == 0, the
  // convention of the 3DGS evaluations); 0 = no test frames.
  int test_every = 0;
  // 3D instance ground truth to use instead of what the layout offers (a PLY: vertices with
  // `label`, or a mesh whose faces carry `object_id` such as Replica's habitat/mesh_semantic.ply;
  // see instance_ground_truth.h). In the frame of the dataset's poses. Empty = the layout's own.
  std::string instance_ground_truth;

  // Throws ccgs::InputError naming the bad field.
  void Check() const;
};

enum class Split { kAll, kTrain, kTest };

// One object of the scene's ground truth.
struct ObjectInfo {
  sdk::label_t id = sdk::kNoObject;
  std::string class_name;
  std::array<std::uint8_t, 3> colour = {0, 0, 0};
};

// What a dataset holds, for `ccgs info` and for checks before a run.
struct DatasetInfo {
  std::string layout;  // "replica", "scannet", "colmap", "nerfstudio"
  std::string path;    // the sequence folder actually read
  // The first frame's camera as stored: its model ("PINHOLE" where the layout has no other) and,
  // for a distorted one, its parameters and intrinsics before undistortion (native resolution).
  std::string camera_model = "PINHOLE";
  bool undistorted = false;
  std::vector<std::pair<std::string, double>> distortion;
  double distorted_fx = 0, distorted_fy = 0, distorted_cx = 0, distorted_cy = 0;
  int frame_count = 0;          // frames offered (after stride and max_frames)
  int source_frame_count = 0;   // frames in the folder (with a usable pose)
  int skipped_frames = 0;       // frames dropped for an invalid pose
  int train_frames = 0, test_frames = 0;
  int native_width = 0, native_height = 0;  // of the first colour image
  int width = 0, height = 0;                // working resolution
  double fx = 0, fy = 0, cx = 0, cy = 0;    // intrinsics of the first frame at the working resolution
  bool has_depth = false;
  int depth_width = 0, depth_height = 0;    // of the depth images as offered (0 without depth)
  bool has_instance_masks = false;
  bool has_semantic_classes = false;
  bool has_point_cloud = false;  // a labelled 3D point cloud
  std::string point_cloud_file;  // the file it is read from (ScanNet: the scan's mesh)
  bool has_mesh = false;         // a scene mesh file
  bool has_objects = false;      // an object list (id, class, colour)
  // Camera centres over the offered frames: axis-aligned bounds and polyline length, metres.
  std::array<double, 3> path_min = {0, 0, 0}, path_max = {0, 0, 0};
  double path_length = 0;
};

// File locations of one frame; empty strings where the dataset has none.
struct FrameFiles {
  std::string name;  // stem of the colour image
  std::string rgb, depth, instance, semantic;
};

class Undistorter;

class Dataset {
 public:
  // Everything a layout reader found, at native resolution and before stride/max_frames.
  struct Contents {
    std::string layout;
    std::string path;
    std::string cameras_file;  // where the intrinsics come from, for messages (empty: the dataset folder)
    std::vector<FrameFiles> files;
    std::vector<sdk::Camera> cameras;        // per frame, native colour intrinsics + pose (pinhole)
    // Per frame, the undistortion of its images into `cameras` (null: stored as pinhole); empty
    // when no frame needs one. Depth and masks are stored at the colour image's size.
    std::vector<std::shared_ptr<const Undistorter>> undistorters;
    std::vector<sdk::Camera> depth_cameras;  // per frame, native depth intrinsics (empty: no depth)
    int skipped_frames = 0;
    float depth_scale = 1.0f / 1000.0f;       // metres per depth unit
    bool depth_may_differ_in_size = false;    // ScanNet: depth has its own resolution
    std::string point_cloud_path, mesh_path, objects_path;
    // ScanNet: the instance ground truth is point_cloud_path (the scan's mesh) labelled through
    // these two (scannet_instances.h); empty elsewhere.
    std::string scannet_segments_path, scannet_aggregation_path;
  };

  Dataset(Contents contents, const DatasetOptions& options);

  const std::string& layout() const { return contents_.layout; }
  const std::string& path() const { return contents_.path; }
  const DatasetOptions& options() const { return options_; }
  int size() const { return static_cast<int>(selected_.size()); }

  // Frame i of the offered frames (0 <= i < size()); Frame::index is i.
  sdk::Frame LoadFrame(int i) const;
  // The frames of a split, loaded in parallel, in order.
  std::vector<sdk::Frame> LoadFrames(Split split = Split::kAll) const;
  // Indices (into 0..size()-1) of a split's frames.
  std::vector<int> FrameIndices(Split split) const;
  bool IsTestFrame(int i) const;
  // Labels drawn on frame i's image as stored (mask files a user's segmenter made from a distorted
  // camera's pictures; at the stored size or at the working size) in the frame as loaded:
  // undistorted like its colour image (nearest neighbour: no invented ids), at the working size.
  // A pinhole frame's labels are only resized when their size differs. The dataset's own instance
  // masks and semantic classes come into the frame the same way.
  sdk::LabelImage LabelsOfStoredImage(int i, const sdk::LabelImage& labels) const;
  // Camera of frame i at the working resolution, without reading any image.
  sdk::Camera CameraAt(int i) const;
  const FrameFiles& FilesAt(int i) const;

  // Ground truth. Each Load* throws when the dataset lacks it (check Has* first).
  bool HasInstanceMasks() const;
  sdk::MaskSet LoadInstanceMasks(int i) const;  // at the working resolution, ids as stored
  bool HasSemanticClasses() const;
  sdk::LabelImage LoadSemanticClasses(int i) const;
  bool HasPointCloud() const { return !contents_.point_cloud_path.empty(); }
  sdk::SegmentedPointCloud LoadPointCloud() const;  // labelled points, world frame
  bool HasMesh() const { return !contents_.mesh_path.empty(); }
  const std::string& MeshPath() const { return contents_.mesh_path; }
  bool HasObjects() const { return !contents_.objects_path.empty(); }
  std::vector<ObjectInfo> LoadObjects() const;

  // Checks every offered frame's files (colour, depth, ground-truth masks) before any is loaded:
  // each must be a non-empty regular file; with `decode`, also a decodable image of the size its
  // camera declares. Throws ccgs::InputError naming the first file at fault.
  void CheckFrameFiles(bool decode = false) const;

  // Reads the first frame's images to report resolutions.
  DatasetInfo Info() const;

 private:
  sdk::Camera Scaled(const sdk::Camera& native, int width, int height) const;
  const Undistorter* UndistorterOf(std::size_t k) const;
  void WorkingSize(int native_width, int native_height, int* width, int* height) const;

  Contents contents_;
  DatasetOptions options_;
  std::vector<int> selected_;  // indices into contents_ of the offered frames
  int native_width_ = 0, native_height_ = 0;
  int native_depth_width_ = 0, native_depth_height_ = 0;
};

// Detects the layout of options.path and opens it. Throws ccgs::InputError naming the folder when
// no known layout is found, or the file at fault when one is malformed, or when it holds no frames.
std::unique_ptr<Dataset> OpenDataset(const DatasetOptions& options);

// The layout readers OpenDataset dispatches to (exposed for tests and for hosts that know the layout).
Dataset::Contents ScanReplica(const std::string& path);
Dataset::Contents ScanScanNet(const std::string& path);
Dataset::Contents ScanColmap(const std::string& path);
Dataset::Contents ScanNerfstudio(const std::string& path);
// "replica", "scannet", "colmap", "nerfstudio", or "" when the folder matches none.
std::string DetectLayout(const std::string& path);

// The info as JSON text (what `ccgs info --json` prints): layout, path, frames, resolutions,
// intrinsics, depth, ground truth and camera-path bounds.
std::string DatasetInfoJson(const DatasetInfo& info);

// Objects JSON as the generator writes it: {"objects": [{"id", "class_name", "colour": [r, g, b]}]}.
std::vector<ObjectInfo> ReadObjectsJson(const std::string& path);
void WriteObjectsJson(const std::string& path, const std::vector<ObjectInfo>& objects);

}  // namespace ccgs::io
