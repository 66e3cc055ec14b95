// Round trips of every exporter: the PLY read back exactly, the GLB / glTF read back through
// tinygltf (a reader we did not write) with the conversions the KHR_gaussian_splatting spec asks
// for, objects.json naming every file, and the errors a user can cause.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "exporters/gltf/gltf_exporter.h"
#include "exporters/registry/registry.h"
#include "framework/core/check.h"
#include "framework/io/ply.h"
#include "framework/scene/field_ply.h"
#include "tests/exporters/export_test_util.h"

namespace ccgs::exporters {
namespace {
namespace fs = std::filesystem;
using testing::FreshDir;
using testing::TestScene;

template <typename T>
const T* AccessorData(const tinygltf::Model& model, int accessor_index, int* count) {
  const auto& accessor = model.accessors.at(accessor_index);
  const auto& view = model.bufferViews.at(accessor.bufferView);
  *count = static_cast<int>(accessor.count);
  return reinterpret_cast<const T*>(model.buffers.at(view.buffer).data.data() + view.byteOffset + accessor.byteOffset);
}

const char* AccessorDataOfView(const tinygltf::Model& model, int view_index) {
  const auto& view = model.bufferViews.at(view_index);
  EXPECT_EQ(view.byteOffset % 8, 0u) << "EXT_structural_metadata wants 8-byte aligned views";
  return reinterpret_cast<const char*>(model.buffers.at(view.buffer).data.data() + view.byteOffset);
}

void CheckGltfModel(const tinygltf::Model& model, const scene::SceneGraph& scene) {
  const auto& f = scene.field();
  ASSERT_NE(std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), "KHR_gaussian_splatting"),
            model.extensionsUsed.end());
  // Root + one node per object + the unlabelled node.
  ASSERT_EQ(model.nodes.size(), scene.objects().size() + 2);
  EXPECT_EQ(model.nodes[0].children.size(), scene.objects().size() + 1);
  const int sh_per = f.sh_coefficients() * 3;
  const int flip[15] = {-1, -1, 1, -1, 1, 1, -1, 1, -1, 1, -1, -1, 1, -1, 1};  // 180 deg about x
  // The object table: row i names object i.
  ASSERT_NE(std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), "EXT_structural_metadata"),
            model.extensionsUsed.end());
  ASSERT_NE(std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), "EXT_mesh_features"),
            model.extensionsUsed.end());
  {
    const auto& table = model.extensions.at("EXT_structural_metadata").Get("propertyTables").Get(0);
    EXPECT_EQ(table.Get("count").GetNumberAsInt(), 4);  // ids 0..3
    const auto& names = table.Get("properties").Get("name");
    const char* bytes = AccessorDataOfView(model, names.Get("values").GetNumberAsInt());
    const auto* offsets = reinterpret_cast<const std::uint32_t*>(AccessorDataOfView(model, names.Get("stringOffsets").GetNumberAsInt()));
    EXPECT_EQ(std::string(bytes + offsets[0], offsets[1] - offsets[0]), "unlabelled");
    EXPECT_EQ(std::string(bytes + offsets[1], offsets[2] - offsets[1]), "chair_1");
    EXPECT_EQ(std::string(bytes + offsets[3], offsets[4] - offsets[3]), "lamp_3");
  }
  for (std::size_t n = 1; n < model.nodes.size(); ++n) {
    const auto& node = model.nodes[n];
    const scene::ObjectNode& object = n <= scene.objects().size() ? scene.objects()[n - 1] : scene.unlabelled();
    EXPECT_EQ(node.name, object.name);
    EXPECT_EQ(node.extras.Get("id").GetNumberAsInt(), object.id);
    EXPECT_EQ(node.extras.Get("gaussians").GetNumberAsInt(), static_cast<int>(object.count()));
    if (!object.class_name.empty()) {
      EXPECT_EQ(node.extras.Get("class").Get<std::string>(), object.class_name);
    }
    const auto& prim = model.meshes.at(node.mesh).primitives.at(0);
    EXPECT_EQ(prim.mode, TINYGLTF_MODE_POINTS);
    ASSERT_TRUE(prim.extensions.count("KHR_gaussian_splatting"));
    EXPECT_EQ(prim.extensions.at("KHR_gaussian_splatting").Get("kernel").Get<std::string>(), "ellipse");
    // 5 basic + 16 SH + _FEATURE_ID_0, which EXT_mesh_features names as the object id.
    EXPECT_EQ(prim.attributes.size(), 5u + 16u + 1u);
    ASSERT_TRUE(prim.extensions.count("EXT_mesh_features"));
    const auto& feature_ids = prim.extensions.at("EXT_mesh_features").Get("featureIds").Get(0);
    EXPECT_EQ(feature_ids.Get("attribute").GetNumberAsInt(), 0);
    EXPECT_EQ(feature_ids.Get("propertyTable").GetNumberAsInt(), 0);
    EXPECT_EQ(feature_ids.Get("nullFeatureId").GetNumberAsInt(), 0);
    EXPECT_EQ(feature_ids.Get("featureCount").GetNumberAsInt(), 1);
    int count = 0;
    const float* pos = AccessorData<float>(model, prim.attributes.at("POSITION"), &count);
    ASSERT_EQ(count, static_cast<int>(object.count()));
    const float* scale = AccessorData<float>(model, prim.attributes.at("KHR_gaussian_splatting:SCALE"), &count);
    const float* opacity = AccessorData<float>(model, prim.attributes.at("KHR_gaussian_splatting:OPACITY"), &count);
    const float* rot = AccessorData<float>(model, prim.attributes.at("KHR_gaussian_splatting:ROTATION"), &count);
    const float* sh0 = AccessorData<float>(model, prim.attributes.at("KHR_gaussian_splatting:SH_DEGREE_0_COEF_0"), &count);
    const float* sh21 = AccessorData<float>(model, prim.attributes.at("KHR_gaussian_splatting:SH_DEGREE_2_COEF_1"), &count);
    const float* sh30 = AccessorData<float>(model, prim.attributes.at("KHR_gaussian_splatting:SH_DEGREE_3_COEF_0"), &count);
    const float* label = AccessorData<float>(model, prim.attributes.at("_FEATURE_ID_0"), &count);
    const float* color = AccessorData<float>(model, prim.attributes.at("COLOR_0"), &count);
    EXPECT_EQ(model.accessors.at(prim.attributes.at("COLOR_0")).type, TINYGLTF_TYPE_VEC4);
    const auto& pos_accessor = model.accessors.at(prim.attributes.at("POSITION"));
    ASSERT_EQ(pos_accessor.minValues.size(), 3u);
    for (std::size_t j = 0; j < object.count(); ++j) {
      const std::size_t i = object.gaussians[j];
      ASSERT_EQ(pos[j * 3 + 0], f.means[i * 3 + 0]);
      ASSERT_EQ(pos[j * 3 + 1], -f.means[i * 3 + 1]);
      ASSERT_EQ(pos[j * 3 + 2], -f.means[i * 3 + 2]);
      for (int a = 0; a < 3; ++a) {
        ASSERT_GE(pos[j * 3 + a], pos_accessor.minValues[a]);
        ASSERT_LE(pos[j * 3 + a], pos_accessor.maxValues[a]);
        ASSERT_FLOAT_EQ(scale[j * 3 + a], std::exp(f.log_scales[i * 3 + a]));
        ASSERT_EQ(sh0[j * 3 + a], f.sh[i * sh_per + a]);
        // coefficient index 4 + 1 = (l=2, m=-1), 9 = (l=3, m=-3)
        ASSERT_FLOAT_EQ(sh21[j * 3 + a], flip[4] * f.sh[i * sh_per + 5 * 3 + a]);
        ASSERT_FLOAT_EQ(sh30[j * 3 + a], flip[8] * f.sh[i * sh_per + 9 * 3 + a]);
      }
      ASSERT_NEAR(opacity[j], 1 / (1 + std::exp(-f.opacity_logits[i])), 1e-6);
      ASSERT_EQ(label[j], static_cast<float>(object.id));
      // COLOR_0 is linear: the sRGB curve applied to the diffuse colour 0.5 + C0 dc.
      for (int c = 0; c < 3; ++c) {
        const double srgb = std::clamp(0.5 + 0.28209479177387814 * f.sh[i * sh_per + c], 0.0, 1.0);
        const double linear = srgb <= 0.04045 ? srgb / 12.92 : std::pow((srgb + 0.055) / 1.055, 2.4);
        ASSERT_NEAR(color[j * 4 + c], linear, 1e-5);
      }
      ASSERT_NEAR(color[j * 4 + 3], opacity[j], 1e-7);
      // glTF x y z w, unit, of R q R^T with R = diag(1, -1, -1): (w, x, y, z) -> (w, x, -y, -z).
      const float* q = &f.rotations[i * 4];
      const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      const float expected[4] = {q[1] / norm, -q[2] / norm, -q[3] / norm, q[0] / norm};  // x y z w
      for (int a = 0; a < 4; ++a) ASSERT_NEAR(rot[j * 4 + a], expected[a], 1e-6);
    }
  }
}

TEST(ExportRoundTrip, EveryFormatWritesAndReadsBack) {
  const fs::path dir = FreshDir("roundtrip");
  const scene::SceneGraph scene = TestScene();
  ExportOptions options;
  options.out_dir = dir / "out";
  options.per_object = true;
  const ExportSummary summary = ExportScene(scene, {"ply", "glb", "gltf", "cloud", "pcd", "spz"}, options);
  // Whole scene + 3 objects for each of 6 formats.
  EXPECT_EQ(summary.files.size(), 6u * 4u);
  for (const auto& file : summary.files) EXPECT_TRUE(fs::exists(file.path)) << file.path;
  EXPECT_TRUE(fs::exists(options.out_dir / "scene.bin"));
  // No temporary left behind.
  for (const auto& entry : fs::directory_iterator(options.out_dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }

  // 3DGS PLY: exact, labels included.
  const sdk::GaussianField back = scene::ReadFieldPly(options.out_dir / "scene.ply");
  EXPECT_EQ(back.means, scene.field().means);
  EXPECT_EQ(back.sh, scene.field().sh);
  EXPECT_EQ(back.rotations, scene.field().rotations);
  EXPECT_EQ(back.labels, scene.field().labels);
  const sdk::GaussianField lamp = scene::ReadFieldPly(options.out_dir / "object_3.ply");
  EXPECT_EQ(lamp.size(), scene.Object(3).count());
  EXPECT_EQ(lamp.labels, std::vector<sdk::label_t>(lamp.size(), 3));

  // Labelled point cloud PLY.
  const auto cloud = io::ReadSegmentedPointCloudPly(options.out_dir / "object_2_points.ply");
  EXPECT_EQ(cloud.labels, std::vector<sdk::label_t>(scene.Object(2).count(), 2));
  EXPECT_EQ(cloud.xyz[3], scene.field().means[scene.Object(2).gaussians[1] * 3]);

  // GLB and glTF through tinygltf.
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  tinygltf::Model glb, gltf;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&glb, &err, &warn, (options.out_dir / "scene.glb").string())) << err;
  CheckGltfModel(glb, scene);
  ASSERT_TRUE(loader.LoadASCIIFromFile(&gltf, &err, &warn, (options.out_dir / "scene.gltf").string())) << err;
  CheckGltfModel(gltf, scene);
  tinygltf::Model one;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&one, &err, &warn, (options.out_dir / "object_1.glb").string())) << err;
  ASSERT_EQ(one.nodes.size(), 2u);
  EXPECT_EQ(one.nodes[1].name, "chair_1");

  // objects.json: every object, its class, count and files.
  std::ifstream in(summary.objects_json);
  const auto doc = nlohmann::json::parse(in);
  ASSERT_EQ(doc["objects"].size(), 3u);
  EXPECT_EQ(doc["objects"][0]["class"], "chair");
  EXPECT_TRUE(doc["objects"][1]["class"].is_null());
  EXPECT_EQ(doc["objects"][2]["gaussians"], scene.Object(3).count());
  EXPECT_EQ(doc["objects"][2]["files"].size(), 6u);
  EXPECT_EQ(doc["scene"]["files"].size(), 6u);
  // The SPZ scene file holds the objects in order, then the unlabelled Gaussians.
  std::size_t first = 0;
  for (std::size_t o = 0; o < 3; ++o) {
    ASSERT_EQ(doc["objects"][o]["ranges"].size(), 1u);
    EXPECT_EQ(doc["objects"][o]["ranges"][0]["path"], "scene.spz");
    EXPECT_EQ(doc["objects"][o]["ranges"][0]["first"], first);
    EXPECT_EQ(doc["objects"][o]["ranges"][0]["count"], scene.objects()[o].count());
    first += scene.objects()[o].count();
  }
  EXPECT_EQ(doc["scene"]["unlabelled_ranges"][0]["first"], first);
  EXPECT_EQ(doc["scene"]["gaussians"], scene.field().size());
  for (const auto& object : doc["objects"]) {
    for (const auto& file : object["files"]) EXPECT_TRUE(fs::exists(options.out_dir / file["path"].get<std::string>()));
  }
  fs::remove_all(dir);
}

TEST(ExportRoundTrip, WithoutAxisConversionValuesAreCopied) {
  const fs::path dir = FreshDir("noaxes");
  const scene::SceneGraph scene = TestScene(300);
  ExportOptions options;
  options.out_dir = dir;
  options.gltf_y_up = false;
  WriteSplatGltf(dir / "a.glb", scene, {&scene.Object(2)}, options, true);
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, (dir / "a.glb").string())) << err;
  int count = 0;
  const auto& prim = model.meshes.at(0).primitives.at(0);
  const float* pos = AccessorData<float>(model, prim.attributes.at("POSITION"), &count);
  const float* sh = AccessorData<float>(model, prim.attributes.at("KHR_gaussian_splatting:SH_DEGREE_1_COEF_0"), &count);
  const std::size_t i = scene.Object(2).gaussians[7];
  EXPECT_EQ(pos[7 * 3 + 1], scene.field().means[i * 3 + 1]);
  EXPECT_FLOAT_EQ(sh[7 * 3 + 2], scene.field().sh[i * 48 + 3 + 2]);
  fs::remove_all(dir);
}

TEST(ExportRoundTrip, UnlabelledGaussiansCanBeLeftOut) {
  const fs::path dir = FreshDir("nounlabelled");
  const scene::SceneGraph scene = TestScene(500);
  ASSERT_GT(scene.unlabelled().count(), 0u);
  ExportOptions options;
  options.out_dir = dir;
  options.include_unlabelled = false;
  ExportScene(scene, {"ply", "glb"}, options);
  const auto back = scene::ReadFieldPly(dir / "scene.ply");
  EXPECT_EQ(back.size(), scene.field().size() - scene.unlabelled().count());
  EXPECT_EQ(std::count(back.labels.begin(), back.labels.end(), 0), 0);
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, (dir / "scene.glb").string())) << err;
  EXPECT_EQ(model.nodes.size(), scene.objects().size() + 1);
  fs::remove_all(dir);
}

TEST(ExportErrors, EmptyFieldUnknownFormatAndUnwritableFolder) {
  const fs::path dir = FreshDir("errors");
  ExportOptions options;
  options.out_dir = dir / "out";
  const scene::SceneGraph empty{sdk::GaussianField{}};
  try {
    ExportScene(empty, {"ply"}, options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
  const scene::SceneGraph scene = TestScene(200);
  try {
    ExportScene(scene, {"obj2"}, options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown export format 'obj2'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("glb"), std::string::npos) << e.what();
  }
  // A file where the folder should be.
  { std::ofstream(dir / "file") << "x"; }
  options.out_dir = dir / "file" / "out";
  EXPECT_THROW(ExportScene(scene, {"ply"}, options), Error);
  // By extension.
  EXPECT_EQ(BuiltinExporters().Get(".pcd").name(), "pcd");
  EXPECT_EQ(BuiltinExporters().Get("stl").name(), "mesh");
  EXPECT_EQ(BuiltinExporters().Get("spz").name(), "spz");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::exporters
