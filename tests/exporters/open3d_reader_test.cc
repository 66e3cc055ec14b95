// Open3D (its tensor point-cloud reader, which skips ushort/short/char/uint properties) reads the
// labelled PLY and PCD exports and finds the label attribute and the colours with the right values.
#include <gtest/gtest.h>

#include <open3d/core/Tensor.h>
#include <open3d/t/geometry/PointCloud.h>
#include <open3d/t/io/PointCloudIO.h>

#include "exporters/registry/registry.h"
#include "tests/exporters/export_test_util.h"

namespace ccgs::exporters {
namespace {
namespace fs = std::filesystem;

std::vector<std::int64_t> LabelsOf(const open3d::t::geometry::PointCloud& pcd) {
  const auto t = pcd.GetPointAttr("label").To(open3d::core::Int64).Contiguous();
  const auto* p = t.GetDataPtr<std::int64_t>();
  return std::vector<std::int64_t>(p, p + t.GetShape()[0]);
}

void CheckCloud(const fs::path& path, const scene::SceneGraph& scene, const std::vector<std::uint32_t>& indices) {
  open3d::t::geometry::PointCloud pcd;
  ASSERT_TRUE(open3d::t::io::ReadPointCloud(path.string(), pcd)) << path;
  ASSERT_TRUE(pcd.HasPointAttr("label")) << path << ": Open3D found no label attribute";
  const auto labels = LabelsOf(pcd);
  ASSERT_EQ(labels.size(), indices.size()) << path;
  const auto positions = pcd.GetPointPositions().To(open3d::core::Float32).Contiguous();
  const float* xyz = positions.GetDataPtr<float>();
  for (std::size_t j = 0; j < indices.size(); ++j) {
    const std::size_t i = indices[j];
    ASSERT_EQ(labels[j], scene.field().labels[i]) << path << " point " << j;
    ASSERT_EQ(xyz[j * 3 + 1], scene.field().means[i * 3 + 1]) << path << " point " << j;
  }
  ASSERT_TRUE(pcd.HasPointColors()) << path;
  // The diffuse colour in display values (Open3D gives uint8 or 0..1 floats, by file type).
  const auto& colours = pcd.GetPointColors();
  const double unit = colours.GetDtype() == open3d::core::UInt8 ? 255.0 : 1.0;
  const auto rgb = colours.To(open3d::core::Float64).Contiguous();
  const double* c = rgb.GetDataPtr<double>();
  for (std::size_t j = 0; j < indices.size(); j += 97) {
    const auto expected = DcToRgb8(&scene.field().sh[indices[j] * scene.field().sh_coefficients() * 3]);
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(c[j * 3 + a] / unit, expected[a] / 255.0, 1e-6) << path << " point " << j;
  }
}

TEST(Open3dReader, ReadsLabelledPlyAndPcdWithTheirLabels) {
  const fs::path dir = testing::FreshDir("open3d");
  const scene::SceneGraph scene = testing::TestScene(2000);
  ExportOptions options;
  options.out_dir = dir;
  options.per_object = true;
  ExportScene(scene, {"cloud", "pcd"}, options);
  std::vector<std::uint32_t> all(scene.field().size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
  CheckCloud(dir / "scene_points.ply", scene, all);
  CheckCloud(dir / "scene.pcd", scene, all);
  CheckCloud(dir / "object_2_points.ply", scene, scene.Object(2).gaussians);
  CheckCloud(dir / "object_3.pcd", scene, scene.Object(3).gaussians);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::exporters
