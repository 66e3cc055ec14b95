#include "framework/synth/generate.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "framework/core/check.h"
#include "framework/core/timer.h"
#include "framework/io/dataset.h"
#include "framework/io/image_io.h"
#include "framework/synth/raycaster.h"

namespace ccgs::synth {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("ccgs_synth_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// The small room the other tests share: 12 frames at 160x120.
class GeneratedRoom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(TempDir("room"));
    options_ = new GenerateOptions;
    options_->frames = 12;
    options_->width = 160;
    options_->height = 120;
    options_->seed = 7;
    core::Timer timer;
    summary_ = new GenerateSummary(GenerateRoom(*options_, dir_->string()));
    std::printf("generated 12 frames at 160x120 in %.2f s (%lld ground-truth points)\n", timer.Seconds(),
                static_cast<long long>(summary_->gt_points));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete options_;
    delete summary_;
  }
  static fs::path* dir_;
  static GenerateOptions* options_;
  static GenerateSummary* summary_;
};
fs::path* GeneratedRoom::dir_ = nullptr;
GenerateOptions* GeneratedRoom::options_ = nullptr;
GenerateSummary* GeneratedRoom::summary_ = nullptr;

TEST_F(GeneratedRoom, ReadsBackThroughTheReplicaReader) {
  io::DatasetOptions options;
  options.path = dir_->string();
  auto ds = io::OpenDataset(options);
  EXPECT_EQ(ds->layout(), "replica");
  EXPECT_EQ(ds->size(), 12);
  const io::DatasetInfo info = ds->Info();
  EXPECT_EQ(info.width, 160);
  EXPECT_EQ(info.height, 120);
  EXPECT_DOUBLE_EQ(info.fx, 80);
  EXPECT_DOUBLE_EQ(info.cx, 79.5);
  EXPECT_TRUE(info.has_depth);
  EXPECT_TRUE(info.has_instance_masks);
  EXPECT_TRUE(info.has_semantic_classes);
  EXPECT_TRUE(info.has_point_cloud);
  EXPECT_TRUE(info.has_mesh);
  EXPECT_TRUE(info.has_objects);
  const nlohmann::json j = nlohmann::json::parse(io::DatasetInfoJson(info));  // `ccgs info --json`
  EXPECT_EQ(j["layout"], "replica");
  EXPECT_EQ(j["frames"], 12);
  EXPECT_EQ(j["resolution"], nlohmann::json::array({160, 120}));
  EXPECT_EQ(j["depth_resolution"], nlohmann::json::array({160, 120}));
  EXPECT_EQ(j["intrinsics"]["fy"], 80.0);
  EXPECT_EQ(j["intrinsics"]["cy"], 59.5);
  for (const char* gt : {"instance_masks", "semantic_classes", "point_cloud", "mesh", "objects"}) {
    EXPECT_EQ(j["ground_truth"][gt], true) << gt;
  }
  // The camera path stays inside the 6 x 5 x 2.8 m room.
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(info.path_min[a], a == 2 ? 0.0 : -2.5);
    EXPECT_LT(info.path_max[a], a == 2 ? 2.8 : 2.5);
  }
  const auto objects = ds->LoadObjects();
  EXPECT_EQ(static_cast<int>(objects.size()), summary_->objects);
  int things = 0, chairs = 0;
  for (const auto& o : objects) {
    things += o.class_name != "floor" && o.class_name != "wall" && o.class_name != "ceiling";
    chairs += o.class_name == "chair";
  }
  EXPECT_GE(things, 10);
  EXPECT_EQ(chairs, 2);
  const sdk::SegmentedPointCloud cloud = ds->LoadPointCloud();
  EXPECT_EQ(static_cast<std::int64_t>(cloud.size()), summary_->gt_points);
  std::set<sdk::label_t> labelled(cloud.labels.begin(), cloud.labels.end());
  EXPECT_EQ(static_cast<int>(labelled.size()), summary_->objects);  // every object has visible surface
}

// Every depth pixel, back-projected with the stored pose and intrinsics, lies within 1 mm of the
// generated surface of the object its instance pixel names.
TEST_F(GeneratedRoom, DepthAndInstanceIdsRoundTrip) {
  io::DatasetOptions options;
  options.path = dir_->string();
  auto ds = io::OpenDataset(options);
  const Scene scene = BuildRoomScene(options_->seed);
  const Raycaster raycaster(scene);
  std::map<sdk::label_t, std::vector<float>> points;
  std::size_t pixels = 0;
  for (int i = 0; i < ds->size(); ++i) {
    const sdk::Frame f = ds->LoadFrame(i);
    const sdk::MaskSet masks = ds->LoadInstanceMasks(i);
    const auto& m = f.camera.cam_to_world;
    for (int y = 0; y < f.depth.height; ++y) {
      for (int x = 0; x < f.depth.width; ++x) {
        const float z = f.depth.at(x, y)[0];
        const sdk::label_t id = masks.labels.at(x, y)[0];
        ASSERT_GT(z, 0.0f) << "closed room: every ray hits";
        ASSERT_NE(id, sdk::kNoObject);
        const double cx = (x - f.camera.cx) / f.camera.fx * z, cy = (y - f.camera.cy) / f.camera.fy * z;
        auto& list = points[id];
        for (int a = 0; a < 3; ++a) {
          list.push_back(static_cast<float>(m[a * 4] * cx + m[a * 4 + 1] * cy + m[a * 4 + 2] * z + m[a * 4 + 3]));
        }
        ++pixels;
      }
    }
  }
  EXPECT_EQ(pixels, 12u * 160 * 120);
  double worst = 0;
  for (const auto& [id, list] : points) {
    const std::vector<float> d = raycaster.DistanceToObject(id, list);
    for (float v : d) worst = std::max(worst, static_cast<double>(v));
  }
  std::printf("worst back-projection distance to the labelled object: %.3f mm\n", worst * 1e3);
  EXPECT_LE(worst, 0.001);
}

TEST_F(GeneratedRoom, ObjectsLeaveTheViewAndComeBack) {
  io::DatasetOptions options;
  options.path = dir_->string();
  auto ds = io::OpenDataset(options);
  std::map<sdk::label_t, std::vector<bool>> seen;
  for (int i = 0; i < ds->size(); ++i) {
    const sdk::MaskSet masks = ds->LoadInstanceMasks(i);
    for (const auto& mask : masks.masks) {
      auto& s = seen[mask.id];
      s.resize(12, false);
      if (mask.area >= 20) s[static_cast<std::size_t>(i)] = true;
    }
  }
  int returning = 0;
  for (const auto& [id, s] : seen) {
    // Seen, then unseen for at least 3 frames, then seen again.
    int state = 0, gap = 0;
    for (bool v : s) {
      if (state == 0 && v) state = 1;
      else if (state == 1 && !v) state = 2, gap = 1;
      else if (state == 2 && !v) ++gap;
      else if (state == 2 && v) state = gap >= 3 ? 3 : 1;
    }
    returning += state == 3;
  }
  EXPECT_GE(returning, 3);
}

TEST(Generate, SceneHasTheHardCases) {
  const Scene scene = BuildRoomScene(3);
  std::vector<const SceneObject*> chairs;
  const SceneObject* mug = nullptr;
  const SceneObject* table = nullptr;
  for (const SceneObject& o : scene.objects) {
    if (o.class_name == "chair") chairs.push_back(&o);
    if (o.class_name == "mug") mug = &o;
    if (o.class_name == "table") table = &o;
  }
  ASSERT_EQ(chairs.size(), 2u);
  // Identical: same triangles, same material, vertices differ by one translation.
  EXPECT_EQ(chairs[0]->triangles, chairs[1]->triangles);
  EXPECT_EQ(chairs[0]->material.seed, chairs[1]->material.seed);
  const float shift = chairs[1]->vertices[0] - chairs[0]->vertices[0];
  EXPECT_GT(shift, 0.45f);  // side by side, not overlapping
  for (std::size_t i = 0; i < chairs[0]->vertices.size(); ++i) {
    EXPECT_NEAR(chairs[1]->vertices[i] - chairs[0]->vertices[i], i % 3 == 0 ? shift : 0.0f, 1e-5f);
  }
  ASSERT_TRUE(mug && table);
  float mug_bottom = 1e9f, table_top = -1e9f;
  for (std::size_t i = 2; i < mug->vertices.size(); i += 3) mug_bottom = std::min(mug_bottom, mug->vertices[i]);
  for (std::size_t i = 2; i < table->vertices.size(); i += 3) table_top = std::max(table_top, table->vertices[i]);
  EXPECT_NEAR(mug_bottom, table_top, 0.002f);
}

TEST(Generate, DeterministicForASeedAndHardPresetJumps) {
  GenerateOptions options;
  options.frames = 5;
  options.width = 64;
  options.height = 48;
  options.gt_point_density = 200;
  options.seed = 11;
  const fs::path a = TempDir("det_a"), b = TempDir("det_b"), c = TempDir("det_c"), h = TempDir("det_hard");
  GenerateRoom(options, a.string());
  GenerateRoom(options, b.string());
  for (const char* file : {"rgb/rgb_3.png", "depth/depth_4.png", "semantic_instance/semantic_instance_2.png",
                           "traj_w_c.txt", "gt_point_cloud.ply", "gt_objects.json"}) {
    EXPECT_EQ(ReadBytes(a / file), ReadBytes(b / file)) << file;
  }
  options.seed = 12;
  GenerateRoom(options, c.string());
  EXPECT_NE(ReadBytes(a / "rgb/rgb_3.png"), ReadBytes(c / "rgb/rgb_3.png"));
  options.preset = "hard";
  options.frames = 20;
  GenerateRoom(options, h.string());
  options.preset = "room";
  const Scene scene = BuildRoomScene(options.seed);
  auto mean_step = [&](const GenerateOptions& o) {
    double sum = 0;
    for (int i = 1; i < o.frames; ++i) {
      const auto p = GeneratedCamera(o, scene, i - 1).cam_to_world, q = GeneratedCamera(o, scene, i).cam_to_world;
      sum += std::hypot(p[3] - q[3], p[7] - q[7], p[11] - q[11]);
    }
    return sum / (o.frames - 1);
  };
  GenerateOptions hard = options;
  hard.preset = "hard";
  EXPECT_GT(mean_step(hard), 4 * mean_step(options));
  io::DatasetOptions read;
  read.path = h.string();
  EXPECT_EQ(io::OpenDataset(read)->size(), 20);
  // A shorter run into the same folder leaves no stale frames behind.
  options.frames = 5;
  GenerateRoom(options, h.string());
  EXPECT_EQ(io::OpenDataset(read)->size(), 5);
  for (const fs::path& d : {a, b, c, h}) fs::remove_all(d);
}

TEST(Generate, FromAMeshFileOneObjectPerNode) {
  const fs::path dir = TempDir("mesh");
  fs::create_directories(dir);
  // Two unit cubes side by side (OBJ, +Y up), as two named objects.
  std::ofstream obj(dir / "two.obj");
  for (int k = 0; k < 2; ++k) {
    obj << "o cube" << k << "\n";
    for (int v = 0; v < 8; ++v) {
      obj << "v " << (v & 1) + 1.5 * k << " " << ((v >> 1) & 1) << " " << ((v >> 2) & 1) << "\n";
    }
    const int f[6][4] = {{1, 3, 4, 2}, {5, 6, 8, 7}, {1, 2, 6, 5}, {3, 7, 8, 4}, {1, 5, 7, 3}, {2, 4, 8, 6}};
    for (const auto& q : f) {
      obj << "f";
      for (int i : q) obj << " " << i + 8 * k;
      obj << "\n";
    }
  }
  obj.close();
  GenerateOptions options;
  options.frames = 4;
  options.width = 64;
  options.height = 48;
  options.mesh_path = (dir / "two.obj").string();
  options.gt_point_density = 500;
  const GenerateSummary summary = GenerateRoom(options, (dir / "out").string());
  EXPECT_EQ(summary.objects, 2);
  io::DatasetOptions read;
  read.path = (dir / "out").string();
  auto ds = io::OpenDataset(read);
  std::set<sdk::label_t> ids;
  for (int i = 0; i < ds->size(); ++i) {
    for (const auto& m : ds->LoadInstanceMasks(i).masks) ids.insert(m.id);
  }
  EXPECT_EQ(ids, (std::set<sdk::label_t>{1, 2}));
  const auto objects = ds->LoadObjects();
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].class_name, "cube0");
  options.mesh_path = (dir / "absent.obj").string();
  try {
    GenerateRoom(options, (dir / "out2").string());
    FAIL();
  } catch (const ccgs::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.obj"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Generate, OptionsCheckNamesTheField) {
  GenerateOptions options;
  options.preset = "easy";
  try {
    options.Check();
    FAIL();
  } catch (const ccgs::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("preset"), std::string::npos);
  }
  options.preset = "room";
  options.width = 2;
  EXPECT_THROW(options.Check(), ccgs::InputError);
}

}  // namespace
}  // namespace ccgs::synth
