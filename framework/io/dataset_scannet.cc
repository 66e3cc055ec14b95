// A ScanNet SensReader export: color/<n>.jpg, depth/<n>.png (uint16 mm, its own resolution),
// pose/<n>.txt (4x4 camera-to-world), intrinsic/intrinsic_color.txt and intrinsic_depth.txt (4x4).
// Optional ground truth: instance-filt/<n>.png and label-filt/<n>.png (the ScanNet 2D label
// export), and the 3D instances from the scan's <scan>_vh_clean_2.ply, _vh_clean_2.0.010000.segs.json
// and .aggregation.json in the same folder (scannet_instances.h; <scan>_vh_clean_2.labels.ply holds
// semantic classes, not instances, and is not used). Frames whose pose is not finite (ScanNet has
// some) are skipped with a warning.
#include <cmath>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/dataset.h"
#include "framework/io/dataset_internal.h"
#include "framework/io/image_io.h"
#include "framework/io/scannet_instances.h"

namespace ccgs::io {
namespace fs = std::filesystem;

namespace {
sdk::Camera IntrinsicsFrom(const fs::path& file) {
  const std::array<double, 16> k = internal::ReadMatrix4File(file);
  CCGS_CHECK_INPUT(internal::AllFinite(k) && k[0] > 0 && k[5] > 0,
                   file.string() << ": intrinsics must be finite with positive focal lengths");
  sdk::Camera c;
  c.fx = k[0];
  c.fy = k[5];
  c.cx = k[2];
  c.cy = k[6];
  return c;
}
}  // namespace

Dataset::Contents ScanScanNet(const std::string& root) {
  const fs::path dir(root);
  Dataset::Contents c;
  c.layout = "scannet";
  c.path = dir.string();
  c.depth_may_differ_in_size = true;
  std::error_code ec;
  const auto colour = internal::ListNumbered(dir / "color", "", {".jpg", ".png"});
  CCGS_CHECK_INPUT(!colour.empty(), (dir / "color").string() << ": no <n>.jpg images (the dataset is empty)");
  const fs::path intrinsic_colour = dir / "intrinsic" / "intrinsic_color.txt";
  c.cameras_file = intrinsic_colour.string();
  sdk::Camera colour_k = IntrinsicsFrom(intrinsic_colour);
  const ImageFileInfo first = ReadImageInfo(colour.front().path);
  colour_k.width = first.width;
  colour_k.height = first.height;

  const bool has_depth = fs::is_directory(dir / "depth", ec);
  sdk::Camera depth_k;
  if (has_depth) {
    const fs::path intrinsic_depth = dir / "intrinsic" / "intrinsic_depth.txt";
    depth_k = fs::is_regular_file(intrinsic_depth, ec) ? IntrinsicsFrom(intrinsic_depth) : colour_k;
    const auto depth_files = internal::ListNumbered(dir / "depth", "", {".png"});
    CCGS_CHECK_INPUT(!depth_files.empty(), (dir / "depth").string() << ": folder holds no <n>.png depth images");
    const ImageFileInfo d = ReadImageInfo(depth_files.front().path);
    CCGS_CHECK_INPUT(d.channels == 1 && d.bit_depth == 16,
                     depth_files.front().path.string() << ": depth must be single-channel 16-bit PNG");
    depth_k.width = d.width;
    depth_k.height = d.height;
  }
  const bool has_instance = fs::is_directory(dir / "instance-filt", ec);
  const bool has_semantic = fs::is_directory(dir / "label-filt", ec);

  std::vector<long long> skipped;
  for (const auto& file : colour) {
    const std::string n = std::to_string(file.number);
    const fs::path pose_file = dir / "pose" / (n + ".txt");
    const std::array<double, 16> pose = internal::ReadMatrix4File(pose_file);
    if (!internal::AllFinite(pose)) {
      skipped.push_back(file.number);
      continue;
    }
    internal::CheckRigid(pose, pose_file.string());
    FrameFiles f;
    f.name = file.path.stem().string();
    f.rgb = file.path.string();
    auto need = [&](const char* folder) {
      const fs::path p = dir / folder / (n + ".png");
      CCGS_CHECK_INPUT(fs::is_regular_file(p, ec), p.string() << ": file not found (" << f.rgb << " has no "
                                                              << folder << " partner)");
      return p.string();
    };
    if (has_depth) f.depth = need("depth");
    if (has_instance) f.instance = need("instance-filt");
    if (has_semantic) f.semantic = need("label-filt");
    sdk::Camera camera = colour_k;
    camera.cam_to_world = pose;
    c.files.push_back(std::move(f));
    c.cameras.push_back(camera);
    if (has_depth) {
      sdk::Camera d = depth_k;
      d.cam_to_world = pose;
      c.depth_cameras.push_back(d);
    }
  }
  if (!skipped.empty()) {
    std::string list;
    for (std::size_t k = 0; k < skipped.size() && k < 10; ++k) list += (k ? ", " : "") + std::to_string(skipped[k]);
    CCGS_WARN(dir.string() << ": skipped " << skipped.size() << " frame(s) with a non-finite pose (" << list
                           << (skipped.size() > 10 ? ", …" : "") << ")");
  }
  c.skipped_frames = static_cast<int>(skipped.size());
  CCGS_CHECK_INPUT(!c.files.empty(), dir.string() << ": every frame has an invalid pose (the dataset is empty)");
  ScanNetInstanceFiles instances;
  if (FindScanNetInstanceFiles(dir, &instances)) {
    c.point_cloud_path = instances.mesh.string();
    c.scannet_segments_path = instances.segments.string();
    c.scannet_aggregation_path = instances.aggregation.string();
  }
  return c;
}

}  // namespace ccgs::io
