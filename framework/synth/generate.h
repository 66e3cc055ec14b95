// The synthetic sequence generator behind `ccgs generate`: renders a scene (the built-in room or a
// user's mesh) along a camera path and writes a complete dataset in the Replica (Semantic-NeRF)
// layout, which io::OpenDataset reads like real data, plus ground truth Replica lacks:
//
//   rgb/rgb_<i>.png  depth/depth_<i>.png (uint16 mm)  semantic_instance/semantic_instance_<i>.png
//   semantic_class/semantic_class_<i>.png  traj_w_c.txt (camera-to-world, OpenCV axes)
//   gt_point_cloud.ply (x y z, red green blue, int label: points sampled on every object's surface)
//   gt_mesh.ply (the scene mesh with per-vertex int label)   gt_objects.json (id, class name, colour)
//
// For tests and benchmarks, a small room in a temporary folder:
//
//   synth::GenerateOptions options;
//   options.frames = 12;
//   options.width = 160, options.height = 120;   // about a second on two cores
//   synth::GenerateRoom(options, dir);
//   auto dataset = io::OpenDataset({.path = dir});
//
// The camera moves around the room so objects leave the view and come back later; the "hard"
// preset visits the same path in an order with wide baseline jumps between consecutive frames.
// Output is deterministic for a seed.
#pragma once

#include <cstdint>
#include <string>

#include "ccgs/sdk/status.h"
#include "ccgs/sdk/types.h"
#include "framework/synth/scene.h"

namespace ccgs::synth {

struct GenerateOptions {
  int frames = 60;                // number of frames
  int width = 320, height = 240;  // image size; intrinsics fx = fy = W / 2 (90 degree field of view)
  std::uint64_t seed = 1;         // scene jitter, colours and path phase
  std::string preset = "room";    // "room" (smooth path) or "hard" (wide baseline jumps)
  std::string mesh_path;          // empty: the built-in room; else a mesh file assimp reads
  bool mesh_y_up = true;          // the mesh file is +Y up (glTF convention); false: +Z up
  double laps = 1.25;             // turns of the camera path over the sequence
  double gt_point_density = 2500; // ground-truth points per square metre of surface
  bool write_mesh = true;         // write gt_mesh.ply

  void Check() const;  // throws ccgs::InputError naming the field
};

struct GenerateSummary {
  int frames = 0;
  int objects = 0;               // including floor, walls and ceiling
  std::int64_t gt_points = 0;
  double seconds = 0;
  std::string out_dir;
};

// Writes the dataset into out_dir (created when missing; existing frame files are replaced).
GenerateSummary GenerateRoom(const GenerateOptions& options, const std::string& out_dir,
                             const sdk::ProgressCallback& progress = {});

// The camera of frame i (intrinsics and pose) exactly as GenerateRoom renders it.
sdk::Camera GeneratedCamera(const GenerateOptions& options, const Scene& scene, int i);

}  // namespace ccgs::synth
