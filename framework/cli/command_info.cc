// `ccgs info PATH [--json]`: what a dataset folder holds — layout, frame count, resolutions,
// intrinsics, depth, ground truth, the camera path's bounds — as io::OpenDataset reads it.
#include <cstdio>
#include <sstream>
#include <string>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/core/check.h"
#include "framework/io/dataset.h"

namespace ccgs::cli {
namespace {

struct InfoArgs {
  std::string path;
  int stride = 1;
  int max_frames = 0;
  std::string size;  // WxH, empty = native
  int test_every = 0;
  std::string instance_ground_truth;
  bool json = false;
  bool check = false;
};

const char* YesNo(bool v) { return v ? "yes" : "no"; }

CommandAction Setup(CLI::App& command, const GlobalOptions&) {
  auto args = std::make_shared<InfoArgs>();
  command.add_option("path", args->path, "Dataset folder (Replica, ScanNet export, COLMAP model or nerfstudio transforms.json)")->required();
  command.add_option("--stride", args->stride, "Take every k-th frame")->capture_default_str()->check(CLI::Range(1, 1 << 20));
  command.add_option("--max-frames", args->max_frames, "At most this many frames (0 = all)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1 << 24));
  command.add_option("--size", args->size, "Working resolution WxH (intrinsics scaled to match)");
  command.add_option("--test-every", args->test_every, "Hold out every n-th frame for testing (0 = none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1 << 20));
  command.add_option("--instance-gt", args->instance_ground_truth,
                     "3D instance ground truth instead of the dataset's own (a PLY with a vertex 'label' or a face "
                     "'object_id', e.g. Replica's habitat/mesh_semantic.ply)");
  command.add_flag("--check", args->check,
                   "Also check every frame file: a regular, decodable image of the size its camera declares "
                   "(exit 1 naming the first bad file)");
  command.add_flag("--json", args->json, "Print the information as JSON");
  return [args]() {
    io::DatasetOptions options = DatasetOptionsOf(args->path, args->test_every, args->instance_ground_truth, args->size);
    options.stride = args->stride;
    options.max_frames = args->max_frames;
    const auto dataset = io::OpenDataset(options);
    if (args->check) dataset->CheckFrameFiles(/*decode=*/true);
    const io::DatasetInfo info = dataset->Info();
    if (args->json) {
      std::printf("%s\n", io::DatasetInfoJson(info).c_str());
      return 0;
    }
    std::printf("dataset      %s\n", info.path.c_str());
    if (args->check) std::printf("checked      every frame file of the %d frames decodes at its declared size\n", info.frame_count);
    std::printf("layout       %s\n", info.layout.c_str());
    std::printf("frames       %d (of %d in the folder", info.frame_count, info.source_frame_count);
    if (info.skipped_frames > 0) std::printf(", %d skipped for an invalid pose", info.skipped_frames);
    std::printf("); %d train, %d test\n", info.train_frames, info.test_frames);
    std::printf("resolution   %dx%d (native %dx%d)\n", info.width, info.height, info.native_width, info.native_height);
    std::printf("intrinsics   fx %.3f  fy %.3f  cx %.3f  cy %.3f%s\n", info.fx, info.fy, info.cx, info.cy,
                info.undistorted ? " (pinhole, after undistortion)" : "");
    if (info.undistorted) {
      std::string parameters;
      for (const auto& [name, value] : info.distortion) {
        char number[32];
        std::snprintf(number, sizeof number, "%g", value);
        parameters += (parameters.empty() ? "" : ", ") + name + " " + number;
      }
      std::printf("camera       %s (%s), undistorted on load to a %dx%d pinhole camera\n", info.camera_model.c_str(),
                  parameters.c_str(), info.native_width, info.native_height);
      std::printf("distorted    fx %.3f  fy %.3f  cx %.3f  cy %.3f (as stored)\n", info.distorted_fx, info.distorted_fy,
                  info.distorted_cx, info.distorted_cy);
    } else {
      std::printf("camera       %s\n", info.camera_model.c_str());
    }
    if (info.has_depth) {
      std::printf("depth        yes, %dx%d\n", info.depth_width, info.depth_height);
    } else {
      std::printf("depth        no\n");
    }
    std::printf("ground truth instance masks %s, semantic classes %s, labelled point cloud %s, mesh %s, objects %s\n",
                YesNo(info.has_instance_masks), YesNo(info.has_semantic_classes), YesNo(info.has_point_cloud),
                YesNo(info.has_mesh), YesNo(info.has_objects));
    if (info.has_point_cloud) std::printf("3D instances %s\n", info.point_cloud_file.c_str());
    std::printf("camera path  x [%.3f, %.3f]  y [%.3f, %.3f]  z [%.3f, %.3f], length %.3f m\n", info.path_min[0],
                info.path_max[0], info.path_min[1], info.path_max[1], info.path_min[2], info.path_max[2],
                info.path_length);
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(info, "info", "Show what a dataset folder holds (layout, frames, resolutions, ground truth)",
                      Setup);

}  // namespace ccgs::cli
