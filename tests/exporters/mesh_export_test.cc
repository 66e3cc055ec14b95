// Per-object meshes: Gaussians lying flat on two spheres are meshed (Poisson and ball pivoting),
// written in every mesh format and read back by assimp / tinygltf; the surfaces must lie on the
// spheres, in the same frame as the splat exports, with the same colour and the object id.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <tiny_gltf.h>

#include "exporters/mesh/mesh_exporter.h"
#include "exporters/registry/registry.h"
#include "framework/core/check.h"
#include "framework/io/ply.h"
#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/field_ply.h"
#include "tests/exporters/export_test_util.h"

namespace ccgs::exporters {
namespace {
namespace fs = std::filesystem;

using testing::kSpheres;
using testing::Sphere;
using testing::SphereScene;

// Fraction of the mesh's vertices within `tolerance` (relative) of the sphere's surface.
double OnSphere(const TriangleMesh& mesh, const Sphere& s, double tolerance) {
  std::size_t near = 0;
  const std::size_t v = mesh.vertices.size() / 3;
  for (std::size_t k = 0; k < v; ++k) {
    double d = 0;
    for (int a = 0; a < 3; ++a) d += std::pow(mesh.vertices[k * 3 + a] - s.centre[a], 2);
    near += std::abs(std::sqrt(d) - s.radius) < tolerance * s.radius;
  }
  return v ? static_cast<double>(near) / v : 0.0;
}

TEST(MeshExport, PoissonMeshesLieOnTheObjectsInEveryFormat) {
  const fs::path dir = testing::FreshDir("mesh");
  const scene::SceneGraph scene = SphereScene(1500);
  for (const std::string extension : {"obj", "gltf", "glb", "ply", "stl"}) {
    ExportOptions options;
    options.out_dir = dir / extension;
    options.mesh.extension = extension;
    options.mesh.poisson_depth = 6;
    const auto summary = ExportScene(scene, {"mesh"}, options);
    const bool gltf = extension == "gltf" || extension == "glb";
    // Per object, plus the whole scene as one glTF with a node per object.
    ASSERT_EQ(summary.files.size(), gltf ? 3u : 2u) << extension;
    for (int s = 0; s < 2; ++s) {
      const fs::path path = options.out_dir / ("object_" + std::to_string(s + 1) + "_mesh." + extension);
      ASSERT_TRUE(fs::exists(path)) << path;
      const TriangleMesh mesh = ReadMesh(path);
      EXPECT_GT(mesh.triangles.size() / 3, 200u) << path;
      // Every mesh format is in glTF's +Y-up frame (exporters/common/frame.h); the field has no
      // recorded up, so OpenCV's -y is up: the sphere at (x, -y, -z).
      Sphere sphere = kSpheres[s];
      sphere.centre[1] = -sphere.centre[1], sphere.centre[2] = -sphere.centre[2];
      EXPECT_GT(OnSphere(mesh, sphere, 0.1), 0.9) << path;
    }
    if (gltf) {
      EXPECT_EQ(ReadMesh(options.out_dir / ("scene_mesh." + extension)).vertices.size(),
                ReadMesh(options.out_dir / ("object_1_mesh." + extension)).vertices.size() +
                    ReadMesh(options.out_dir / ("object_2_mesh." + extension)).vertices.size());
    }
    for (const auto& entry : fs::directory_iterator(options.out_dir)) {
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
      EXPECT_TRUE(entry.is_regular_file()) << entry.path() << ": staging folder left behind";
    }
  }
  EXPECT_TRUE(fs::exists(dir / "obj" / "object_1_mesh.mtl"));
  EXPECT_TRUE(fs::exists(dir / "gltf" / "object_1_mesh.bin"));
  if (!HasFailure()) fs::remove_all(dir);
}

TEST(MeshExport, BallPivotingAndTooFewSamples) {
  const scene::SceneGraph scene = SphereScene(1500);
  MeshOptions options;
  options.method = "ball_pivoting";
  const TriangleMesh mesh = ReconstructObjectMesh(scene.field(), scene.Object(2), options);
  EXPECT_GT(mesh.triangles.size() / 3, 500u);
  EXPECT_GT(OnSphere(mesh, kSpheres[1], 0.02), 0.99);
  ASSERT_EQ(mesh.colors.size(), mesh.vertices.size());
  // Diffuse colour of dc (1, 0, -1): 0.5 + 0.2821 * dc -> (199, 128, 56).
  EXPECT_EQ(mesh.colors[0], 199);
  EXPECT_EQ(mesh.colors[1], 128);
  EXPECT_EQ(mesh.colors[2], 56);
  options.min_points = 5000;
  EXPECT_TRUE(ReconstructObjectMesh(scene.field(), scene.Object(2), options).triangles.empty());
  options.method = "marching";
  EXPECT_THROW(options.Check(), InputError);
  options.method = "poisson";
  options.extension = "fbx";
  try {
    options.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh format 'fbx' is not written"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("use glb"), std::string::npos) << e.what();
  }
}

// A rug (a 1.2 x 0.8 m sheet of Gaussians 2 mm thick) gets a thin sheet, not a blob; a small
// object of 40 Gaussians still gets a mesh; every mesh stays within 5 cm of its Gaussians' box.
TEST(MeshExport, ThinObjectsGetASheetAndSmallOnesStillAMesh) {
  sdk::SegmentedPointCloud cloud;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 40; ++j) {
      cloud.xyz.insert(cloud.xyz.end(), {0.02f * i, 0.02f * j, 0.001f * u(rng)});
      cloud.rgb.insert(cloud.rgb.end(), {200, 30, 30});
      cloud.labels.push_back(1);
    }
  }
  for (int k = 0; k < 40; ++k) {
    cloud.xyz.insert(cloud.xyz.end(), {3 + 0.05f * u(rng), 0.05f * u(rng), 0.5f + 0.05f * u(rng)});
    cloud.rgb.insert(cloud.rgb.end(), {30, 200, 30});
    cloud.labels.push_back(2);
  }
  const scene::SceneGraph scene(scene::FieldFromPointCloud(cloud, 0.01f));
  for (const auto& node : scene.objects()) {
    const TriangleMesh mesh = ReconstructObjectMesh(scene.field(), node, MeshOptions{});
    ASSERT_FALSE(mesh.triangles.empty()) << "object " << node.id;
    scene::Bounds box;
    for (std::size_t k = 0; k < mesh.vertices.size() / 3; ++k) box.Add(&mesh.vertices[k * 3]);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(box.min[a], node.bounds.min[a] - 0.05) << "object " << node.id << " axis " << a;
      EXPECT_LE(box.max[a], node.bounds.max[a] + 0.05) << "object " << node.id << " axis " << a;
    }
    if (node.id == 1) {
      EXPECT_LT(box.max[2] - box.min[2], 0.01);  // as thin as the rug
      EXPECT_NEAR(box.max[0] - box.min[0], 1.18, 0.03);
      EXPECT_NEAR(box.max[1] - box.min[1], 0.78, 0.03);
      // Red, as the rug's Gaussians.
      EXPECT_GT(mesh.colors[0], 180);
      EXPECT_LT(mesh.colors[1], 60);
    }
  }
}

// Axis-aligned box of glTF POSITION accessor data.
scene::Bounds GltfBox(const tinygltf::Model& model, int accessor_index) {
  const auto& accessor = model.accessors.at(accessor_index);
  const auto& view = model.bufferViews.at(accessor.bufferView);
  const float* p = reinterpret_cast<const float*>(model.buffers.at(view.buffer).data.data() + view.byteOffset + accessor.byteOffset);
  scene::Bounds box;
  for (std::size_t k = 0; k < accessor.count; ++k) box.Add(p + k * 3);
  return box;
}

const float* FloatData(const tinygltf::Model& model, int accessor_index) {
  const auto& accessor = model.accessors.at(accessor_index);
  const auto& view = model.bufferViews.at(accessor.bufferView);
  return reinterpret_cast<const float*>(model.buffers.at(view.buffer).data.data() + view.byteOffset + accessor.byteOffset);
}

double Iou(const scene::Bounds& a, const scene::Bounds& b) {
  double inter = 1, va = 1, vb = 1;
  for (int k = 0; k < 3; ++k) {
    inter *= std::max(0.0, double(std::min(a.max[k], b.max[k])) - std::max(a.min[k], b.min[k]));
    va *= a.max[k] - a.min[k];
    vb *= b.max[k] - b.min[k];
  }
  return inter / (va + vb - inter);
}

tinygltf::Model LoadGlb(const fs::path& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path.string())) << path << ": " << err;
  return model;
}

// The splat GLB, the mesh GLB and the mesh PLY of one object share one frame, the field's up turned
// to +Y; the splat PLY stays in the field's axes and agrees after the documented conversion:
// (x, y, z) -> (x, -y, -z) for a field whose up is -y (OpenCV, the default), (x, z, -y) for one
// whose up is +z. The object's colour decodes to the same display value from the splat PLY, the
// splat GLB (linear COLOR_0), the mesh PLY (sRGB bytes) and the mesh GLB (linear COLOR_0).
class MeshExportUp : public ::testing::TestWithParam<bool> {};

TEST_P(MeshExportUp, SplatAndMeshExportsShareOneFrameAndOneColour) {
  const bool z_up = GetParam();
  const fs::path dir = testing::FreshDir(z_up ? "frame_z" : "frame");
  scene::SceneGraph scene = SphereScene(1500);
  if (z_up) scene.set_up({{0, 0, 1}, "option"});
  ExportOptions options;
  options.out_dir = dir;
  options.per_object = true;
  options.mesh.extension = "glb";
  options.mesh.poisson_depth = 6;
  ExportScene(scene, {"glb", "ply", "mesh"}, options);
  options.mesh.extension = "ply";
  ExportScene(scene, {"mesh"}, options);
  const double dc_srgb[3] = {0.5 + 0.28209479 * 1.0, 0.5, 0.5 - 0.28209479};  // the spheres' dc (1, 0, -1)
  for (const auto& node : scene.objects()) {
    const std::string stem = "object_" + std::to_string(node.id);
    const tinygltf::Model splats = LoadGlb(dir / (stem + ".glb"));
    const tinygltf::Model mesh = LoadGlb(dir / (stem + "_mesh.glb"));
    const auto& splat_prim = splats.meshes.at(splats.nodes.at(1).mesh).primitives.at(0);
    const auto& mesh_prim = mesh.meshes.at(mesh.nodes.at(0).mesh).primitives.at(0);
    const scene::Bounds splat_box = GltfBox(splats, splat_prim.attributes.at("POSITION"));
    const scene::Bounds mesh_box = GltfBox(mesh, mesh_prim.attributes.at("POSITION"));
    EXPECT_GE(Iou(splat_box, mesh_box), 0.5) << stem;
    // Against the field's (the PLY's) box after the conversion.
    scene::Bounds converted;
    const auto& b = node.bounds;
    if (z_up) {
      converted.min = {b.min[0], b.min[2], -b.max[1]};
      converted.max = {b.max[0], b.max[2], -b.min[1]};
    } else {
      converted.min = {b.min[0], -b.max[1], -b.max[2]};
      converted.max = {b.max[0], -b.min[1], -b.min[2]};
    }
    EXPECT_GE(Iou(converted, splat_box), 0.99) << stem;
    EXPECT_GE(Iou(converted, mesh_box), 0.5) << stem;
    const TriangleMesh mesh_ply = ReadMesh(dir / (stem + "_mesh.ply"));
    scene::Bounds ply_box;
    for (std::size_t k = 0; k < mesh_ply.vertices.size() / 3; ++k) ply_box.Add(&mesh_ply.vertices[k * 3]);
    EXPECT_GE(Iou(mesh_box, ply_box), 0.99) << stem;
    EXPECT_GE(Iou(converted, ply_box), 0.5) << stem;
    // The splat PLY keeps the field's coordinates and says which way is up.
    const io::PlyData splat_ply = io::ReadPlyHeader(dir / (stem + ".ply"));
    EXPECT_NE(std::find(splat_ply.comments.begin(), splat_ply.comments.end(),
                        std::string("ccgs up ") + (z_up ? "+z" : "-y") + " (world up axis in these coordinates)"),
              splat_ply.comments.end());

    // Ids on the mesh's vertices and in its node.
    EXPECT_EQ(mesh.nodes.at(0).extras.Get("id").GetNumberAsInt(), static_cast<int>(node.id));
    const float* ids = FloatData(mesh, mesh_prim.attributes.at("_FEATURE_ID_0"));
    EXPECT_EQ(ids[0], static_cast<float>(node.id));
    const io::PlyData ply = io::ReadPly(dir / (stem + "_mesh.ply"));
    const auto labels = ply.Element("vertex").GetInt("label");
    EXPECT_EQ(labels, std::vector<std::int32_t>(labels.size(), static_cast<std::int32_t>(node.id)));
    EXPECT_EQ(ply.Element("vertex").GetInt("scalar_label"), labels);

    // Colour, decoded to display values.
    const float* splat_colour = FloatData(splats, splat_prim.attributes.at("COLOR_0"));
    const float* mesh_colour = FloatData(mesh, mesh_prim.attributes.at("COLOR_0"));
    const auto red = ply.Element("vertex").GetInt("red"), blue = ply.Element("vertex").GetInt("blue");
    const int channel_of[2] = {0, 2};
    for (int which = 0; which < 2; ++which) {
      const int c = channel_of[which];
      EXPECT_NEAR(LinearToSrgb(splat_colour[c]), dc_srgb[c], 0.5 / 255 + 1e-4) << stem << " splat GLB";
      EXPECT_NEAR(LinearToSrgb(mesh_colour[c]), dc_srgb[c], 1.0 / 255) << stem << " mesh GLB";
      EXPECT_NEAR((which == 0 ? red : blue)[0] / 255.0, dc_srgb[c], 1.0 / 255) << stem << " mesh PLY";
    }
    const sdk::GaussianField from_ply = scene::ReadFieldPly(dir / (stem + ".ply"));
    EXPECT_NEAR(DcToSrgb(from_ply.sh[0]), dc_srgb[0], 1e-6);
  }
  // The scene-level mesh GLB: a node per object, named, with its id.
  const tinygltf::Model all = LoadGlb(dir / "scene_mesh.glb");
  ASSERT_EQ(all.nodes.size(), 2u);
  EXPECT_EQ(all.nodes[1].name, scene.objects()[1].name);
  EXPECT_EQ(all.nodes[1].extras.Get("id").GetNumberAsInt(), 2);
  EXPECT_EQ(all.scenes.at(0).nodes.size(), 2u);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(UpAxes, MeshExportUp, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "UpPlusZ" : "UpMinusYDefault"; });

}  // namespace
}  // namespace ccgs::exporters
