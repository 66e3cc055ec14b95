// Replica as rendered by Semantic-NeRF: rgb/rgb_<i>.png, depth/depth_<i>.png (uint16 mm),
// semantic_instance/semantic_instance_<i>.png, semantic_class/semantic_class_<i>.png and
// traj_w_c.txt (one row-major 4x4 camera-to-world per line, OpenCV axes). Intrinsics are not
// stored: 90 degree horizontal field of view. The generator adds gt_point_cloud.ply, gt_mesh.ply
// and gt_objects.json beside them. Without gt_point_cloud.ply, the 3D instance ground truth is the
// Replica release's habitat/mesh_semantic.ply when it sits in the sequence folder or one of its
// two parents (instance_ground_truth.h).
#include <algorithm>
#include <sstream>

#include "framework/core/check.h"
#include "framework/io/dataset.h"
#include "framework/io/dataset_internal.h"
#include "framework/io/image_io.h"
#include "framework/io/input_file.h"
#include "framework/io/instance_ground_truth.h"

namespace ccgs::io {
namespace fs = std::filesystem;

namespace {
fs::path SequenceFolder(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path / "traj_w_c.txt", ec)) return path;
  std::vector<fs::path> sequences;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    if (entry.is_directory() && entry.path().filename().string().rfind("Sequence_", 0) == 0 &&
        fs::is_regular_file(entry.path() / "traj_w_c.txt", ec)) {
      sequences.push_back(entry.path());
    }
  }
  CCGS_CHECK_INPUT(!sequences.empty(), path.string() << ": no traj_w_c.txt found");
  std::sort(sequences.begin(), sequences.end());
  return sequences.front();  // Sequence_1 when there are several
}
}  // namespace

Dataset::Contents ScanReplica(const std::string& root) {
  const fs::path dir = SequenceFolder(root);
  Dataset::Contents c;
  c.layout = "replica";
  c.path = dir.string();
  std::error_code ec;
  CCGS_CHECK_INPUT(fs::is_directory(dir / "rgb", ec), (dir / "rgb").string() << ": folder not found");
  const auto rgb = internal::ListNumbered(dir / "rgb", "rgb_", {".png", ".jpg"});
  CCGS_CHECK_INPUT(!rgb.empty(), (dir / "rgb").string() << ": no rgb_<i>.png images (the dataset is empty)");

  // Poses: one 4x4 per non-empty line.
  const fs::path traj = dir / "traj_w_c.txt";
  std::istringstream lines(internal::ReadTextFile(traj));
  std::vector<std::array<double, 16>> poses;
  std::string line;
  int line_number = 0;
  while (std::getline(lines, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = traj.string() + ": line " + std::to_string(line_number);
    poses.push_back(internal::ParseMatrix4(line, where));
    CCGS_CHECK_INPUT(internal::AllFinite(poses.back()), where << ": pose has non-finite values");
    internal::CheckRigid(poses.back(), where);
  }
  CCGS_CHECK_INPUT(poses.size() >= static_cast<std::size_t>(rgb.back().number + 1) || poses.size() == rgb.size(),
                   traj.string() << ": " << poses.size() << " poses for " << rgb.size()
                                 << " images (image numbers up to " << rgb.back().number << ")");

  const bool has_depth = fs::is_directory(dir / "depth", ec);
  const bool has_instance = fs::is_directory(dir / "semantic_instance", ec);
  const bool has_semantic = fs::is_directory(dir / "semantic_class", ec);
  const ImageFileInfo first = ReadImageInfo(rgb.front().path);
  sdk::Camera intrinsics;
  intrinsics.width = first.width;
  intrinsics.height = first.height;
  intrinsics.fx = intrinsics.fy = first.width / 2.0;  // 90 degree horizontal field of view
  intrinsics.cx = (first.width - 1) / 2.0;
  intrinsics.cy = (first.height - 1) / 2.0;

  // Frame numbers index the pose list directly when they fit; otherwise images pair with poses in order.
  const bool by_number = poses.size() >= static_cast<std::size_t>(rgb.back().number + 1);
  for (std::size_t k = 0; k < rgb.size(); ++k) {
    const long long n = rgb[k].number;
    FrameFiles f;
    f.name = rgb[k].path.stem().string();
    f.rgb = rgb[k].path.string();
    auto need = [&](const char* folder, const char* prefix) {
      const fs::path p = dir / folder / (std::string(prefix) + std::to_string(n) + ".png");
      CCGS_CHECK_INPUT(fs::exists(p, ec), p.string() << ": file not found (" << f.rgb << " has no " << folder
                                                     << " partner)");
      CheckRegularFile(p);
      return p.string();
    };
    if (has_depth) f.depth = need("depth", "depth_");
    if (has_instance) f.instance = need("semantic_instance", "semantic_instance_");
    if (has_semantic) f.semantic = need("semantic_class", "semantic_class_");
    sdk::Camera camera = intrinsics;
    camera.cam_to_world = poses[by_number ? static_cast<std::size_t>(n) : k];
    c.files.push_back(std::move(f));
    c.cameras.push_back(camera);
    if (has_depth) c.depth_cameras.push_back(camera);
  }
  if (fs::is_regular_file(dir / "gt_point_cloud.ply", ec)) {
    c.point_cloud_path = (dir / "gt_point_cloud.ply").string();
  } else if (const fs::path mesh = FindReplicaInstanceMesh(dir); !mesh.empty()) {
    c.point_cloud_path = mesh.string();  // the Replica release's instance mesh, beside the renders
  }
  if (fs::is_regular_file(dir / "gt_mesh.ply", ec)) c.mesh_path = (dir / "gt_mesh.ply").string();
  if (fs::is_regular_file(dir / "gt_objects.json", ec)) c.objects_path = (dir / "gt_objects.json").string();
  return c;
}

}  // namespace ccgs::io
