#include "framework/io/dataset.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/dataset_test_helpers.h"
#include "framework/io/image_io.h"
#include "framework/io/ply.h"

namespace ccgs::io {
namespace {
namespace fs = std::filesystem;

using test::ErrorOf;
using test::TempDir;


std::string PoseLine(double x, double y, double z) {
  std::ostringstream s;
  s << "1 0 0 " << x << " 0 1 0 " << y << " 0 0 1 " << z << " 0 0 0 1";
  return s.str();
}

sdk::ImageRgb8 Pattern(int w, int h, int seed) {
  sdk::ImageRgb8 image(w, h, 3);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<std::uint8_t>(i * 13 + seed);
  return image;
}

// A Replica (Semantic-NeRF) sequence of `frames` frames of w x h, numbered 0..frames-1.
void WriteReplica(const fs::path& dir, int frames, int w, int h) {
  for (const char* sub : {"rgb", "depth", "semantic_instance", "semantic_class"}) fs::create_directories(dir / sub);
  std::ofstream traj(dir / "traj_w_c.txt");
  for (int i = 0; i < frames; ++i) {
    const std::string n = std::to_string(i);
    WriteImagePng(dir / "rgb" / ("rgb_" + n + ".png"), Pattern(w, h, i));
    sdk::DepthImage depth(w, h, 1, 1.0f + 0.25f * i);
    WriteDepthPng(dir / "depth" / ("depth_" + n + ".png"), depth);
    sdk::LabelImage instance(w, h, 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) instance.at(x, y)[0] = x < w / 2 ? 3 : (y < h / 2 ? 0 : 700 + i);
    WriteLabelPng(dir / "semantic_instance" / ("semantic_instance_" + n + ".png"), instance);
    WriteLabelPng(dir / "semantic_class" / ("semantic_class_" + n + ".png"), sdk::LabelImage(w, h, 1, 9));
    traj << PoseLine(i * 0.5, 0, 0) << "\n";
  }
}

TEST(Dataset, OptionsCheckNamesTheField) {
  DatasetOptions o;
  o.path = "x";
  o.stride = 0;
  EXPECT_MENTIONS(ErrorOf([&] { o.Check(); }), "stride");
  o.stride = 1;
  o.width = 10;
  EXPECT_MENTIONS(ErrorOf([&] { o.Check(); }), "width and height");
  o.width = 0;
  o.test_every = 1;
  EXPECT_MENTIONS(ErrorOf([&] { o.Check(); }), "test_every");
}

TEST(Dataset, ReplicaFramesIntrinsicsAndGroundTruth) {
  const fs::path dir = TempDir("replica");
  WriteReplica(dir, 12, 8, 6);  // frame 10 and 11 sort after 9, not after 1
  DatasetOptions options;
  options.path = dir.string();
  auto ds = OpenDataset(options);
  EXPECT_EQ(ds->layout(), "replica");
  ASSERT_EQ(ds->size(), 12);
  const sdk::Frame f10 = ds->LoadFrame(10);
  EXPECT_EQ(f10.name, "rgb_10");
  EXPECT_EQ(f10.index, 10);
  EXPECT_DOUBLE_EQ(f10.camera.cam_to_world[3], 5.0);
  EXPECT_EQ(f10.rgb.pixels, Pattern(8, 6, 10).pixels);
  EXPECT_DOUBLE_EQ(f10.camera.fx, 4.0);  // hfov 90 degrees: W / 2
  EXPECT_DOUBLE_EQ(f10.camera.cx, 3.5);
  EXPECT_DOUBLE_EQ(f10.camera.cy, 2.5);
  ASSERT_EQ(f10.depth.width, 8);
  EXPECT_NEAR(f10.depth.pixels[0], 3.5f, 1e-6);
  EXPECT_TRUE(ds->HasInstanceMasks());
  EXPECT_TRUE(ds->HasSemanticClasses());
  EXPECT_FALSE(ds->HasPointCloud());
  const sdk::MaskSet masks = ds->LoadInstanceMasks(2);
  ASSERT_EQ(masks.masks.size(), 2u);
  EXPECT_EQ(masks.masks[0].id, 3);
  EXPECT_EQ(masks.masks[0].area, 24);
  EXPECT_EQ(masks.masks[1].id, 702);
  EXPECT_EQ(masks.masks[1].area, 12);
  EXPECT_EQ(ds->LoadSemanticClasses(0).pixels[5], 9);

  // Stride, cap, working resolution and split.
  options.stride = 3;
  options.max_frames = 3;
  options.width = 4;
  options.height = 3;
  options.test_every = 2;
  ds = OpenDataset(options);
  ASSERT_EQ(ds->size(), 3);
  const sdk::Frame f = ds->LoadFrame(2);
  EXPECT_EQ(f.name, "rgb_6");
  EXPECT_EQ(f.rgb.width, 4);
  EXPECT_EQ(f.depth.width, 4);
  EXPECT_DOUBLE_EQ(f.camera.fx, 2.0);
  EXPECT_DOUBLE_EQ(f.camera.cx, 1.5);  // still the image centre
  EXPECT_EQ(ds->LoadInstanceMasks(2).labels.width, 4);
  EXPECT_EQ(ds->FrameIndices(Split::kTest), (std::vector<int>{0, 2}));
  EXPECT_EQ(ds->FrameIndices(Split::kTrain), (std::vector<int>{1}));
  const auto train = ds->LoadFrames(Split::kTrain);
  ASSERT_EQ(train.size(), 1u);
  EXPECT_EQ(train[0].name, "rgb_3");

  const DatasetInfo info = ds->Info();
  EXPECT_EQ(info.frame_count, 3);
  EXPECT_EQ(info.source_frame_count, 12);
  EXPECT_EQ(info.test_frames, 2);
  EXPECT_EQ(info.native_width, 8);
  EXPECT_EQ(info.width, 4);
  EXPECT_TRUE(info.has_depth);
  EXPECT_DOUBLE_EQ(info.path_max[0], 3.0);
  EXPECT_DOUBLE_EQ(info.path_length, 3.0);
  const nlohmann::json j = nlohmann::json::parse(DatasetInfoJson(info));
  EXPECT_EQ(j["layout"], "replica");
  EXPECT_EQ(j["frames"], 3);
  EXPECT_EQ(j["ground_truth"]["instance_masks"], true);
  fs::remove_all(dir);
}

TEST(Dataset, ReplicaFramesWithUpperCaseExtensionsAreFramesLikeTheOthers) {
  const fs::path dir = TempDir("replica_upper");
  WriteReplica(dir, 6, 8, 6);
  fs::rename(dir / "rgb" / "rgb_3.png", dir / "rgb" / "rgb_3.PNG");  // as some cameras and systems write it
  DatasetOptions options;
  options.path = dir.string();
  auto ds = OpenDataset(options);
  ASSERT_EQ(ds->size(), 6);
  const sdk::Frame f3 = ds->LoadFrame(3);
  EXPECT_EQ(f3.name, "rgb_3");
  EXPECT_DOUBLE_EQ(f3.camera.cam_to_world[3], 1.5);  // its own pose, not the next frame's
  EXPECT_EQ(f3.rgb.pixels, Pattern(8, 6, 3).pixels);
  EXPECT_NEAR(f3.depth.pixels[0], 1.75f, 1e-6);
  fs::remove_all(dir);
}

TEST(Dataset, EightBitDepthIsRefusedNamingTheFile) {
  const fs::path dir = TempDir("replica_depth8");
  WriteReplica(dir, 3, 8, 6);
  WriteImagePng(dir / "depth" / "depth_1.png", sdk::ImageRgb8(8, 6, 1));
  DatasetOptions options;
  options.path = dir.string();
  auto ds = OpenDataset(options);
  EXPECT_NO_THROW(ds->LoadFrame(0));
  try {
    ds->LoadFrame(1);
    ADD_FAILURE() << "an 8-bit depth image was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("depth_1.png: depth image is 8-bit"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Dataset, ReplicaSceneFolderWithSequences) {
  const fs::path dir = TempDir("replica_scene");
  WriteReplica(dir / "Sequence_2", 2, 8, 6);
  WriteReplica(dir / "Sequence_1", 3, 8, 6);
  DatasetOptions options;
  options.path = dir.string();
  auto ds = OpenDataset(options);
  EXPECT_EQ(ds->layout(), "replica");
  EXPECT_EQ(ds->size(), 3);
  EXPECT_EQ(fs::path(ds->path()).filename(), "Sequence_1");
  fs::remove_all(dir);
}

// Replica's habitat/mesh_semantic.ply as the release ships it: vertices with normals and colours,
// quads (and here two triangles) with an int object_id per face.
void WriteReplicaSemanticMesh(const fs::path& path, std::vector<std::int32_t> corners,
                              std::vector<std::uint32_t> offsets, std::vector<std::int32_t> object_ids) {
  fs::create_directories(path.parent_path());
  const std::size_t n = 10;
  std::vector<float> x(n), y(n), z(n, 1.5f), normal(n, 0.0f);
  for (std::size_t i = 0; i < n; ++i) x[i] = static_cast<float>(i), y[i] = static_cast<float>(i % 2);
  PlyElement vertex("vertex", n);
  vertex.Add("x", x).Add("y", y).Add("z", z).Add("nx", normal).Add("ny", normal).Add("nz", normal);
  vertex.Add("red", std::vector<std::uint8_t>(n, 200))
      .Add("green", std::vector<std::uint8_t>(n, 100))
      .Add("blue", std::vector<std::uint8_t>(n, 50));
  PlyElement face("face", object_ids.size());
  face.AddList<std::int32_t>("vertex_indices", std::move(corners), std::move(offsets));
  face.Add("object_id", std::move(object_ids));
  PlyData mesh;
  mesh.elements = {vertex, face};
  WritePly(path, mesh);
}

TEST(Dataset, ReplicaInstanceGroundTruthFromTheReleaseSemanticMesh) {
  // room_0/Sequence_1 (Semantic-NeRF's renders) beside room_0/habitat/mesh_semantic.ply (the
  // Replica release). Each vertex takes the object of most of its faces, ties to the smaller id;
  // a face with a negative id votes for nothing; vertex 8 is on no face.
  const fs::path dir = TempDir("replica_semantic_mesh");
  WriteReplica(dir / "room_0" / "Sequence_1", 2, 8, 6);
  const fs::path mesh = dir / "room_0" / "habitat" / "mesh_semantic.ply";
  WriteReplicaSemanticMesh(mesh, {0, 1, 2, 3, 2, 3, 4, 5, 3, 4, 6, 7, 9, 0, 1, 9, 4, 5},
                           {0, 4, 8, 12, 15, 18}, {5, 9, 9, -1, 12});
  DatasetOptions options;
  options.path = (dir / "room_0").string();
  const auto ds = OpenDataset(options);
  ASSERT_TRUE(ds->HasPointCloud());
  const sdk::SegmentedPointCloud cloud = ds->LoadPointCloud();
  ASSERT_EQ(cloud.size(), 10u);
  EXPECT_EQ(cloud.labels, (std::vector<sdk::label_t>{5, 5, 5, 9, 9, 9, 9, 9, 0, 12}));
  EXPECT_FLOAT_EQ(cloud.xyz[3 * 7], 7.0f);
  EXPECT_FLOAT_EQ(cloud.xyz[3 * 7 + 1], 1.0f);
  EXPECT_FLOAT_EQ(cloud.xyz[3 * 7 + 2], 1.5f);
  EXPECT_EQ(cloud.rgb[3 * 2 + 1], 100);
  const DatasetInfo info = ds->Info();
  EXPECT_EQ(fs::path(info.point_cloud_file), fs::absolute(mesh));
  EXPECT_EQ(nlohmann::json::parse(DatasetInfoJson(info))["ground_truth"]["point_cloud_file"], info.point_cloud_file);

  // A user's own instance cloud, named in the options, replaces what the layout offers.
  const fs::path own = dir / "own_instances.ply";
  PlyElement points("vertex", 2);
  points.Add<float>("x", {0, 1}).Add<float>("y", {0, 0}).Add<float>("z", {0, 0}).Add<std::int32_t>("label", {4, 7});
  PlyData own_ply;
  own_ply.elements = {points};
  WritePly(own, own_ply);
  options.instance_ground_truth = own.string();
  EXPECT_EQ(OpenDataset(options)->LoadPointCloud().labels, (std::vector<sdk::label_t>{4, 7}));
  options.instance_ground_truth = (dir / "missing.ply").string();
  EXPECT_MENTIONS(ErrorOf([&] { OpenDataset(options); }), "missing.ply: file not found");
  options.instance_ground_truth.clear();

  // Malformed meshes name the file and the face.
  WriteReplicaSemanticMesh(mesh, {0, 1, 2, 40}, {0, 4}, {5});
  EXPECT_MENTIONS(ErrorOf([&] { ds->LoadPointCloud(); }), "mesh_semantic.ply: face 0 names vertex 40 of 10");
  {
    PlyElement vertex("vertex", 1);
    vertex.Add<float>("x", {0}).Add<float>("y", {0}).Add<float>("z", {0});
    PlyElement face("face", 1);
    face.AddList<std::int32_t>("vertex_indices", {0, 0, 0}, 3);
    face.Add<float>("object_id", {2.5f});
    PlyData bad;
    bad.elements = {vertex, face};
    WritePly(mesh, bad);
    EXPECT_MENTIONS(ErrorOf([&] { ds->LoadPointCloud(); }), "mesh_semantic.ply: face 0 has object_id 2.5");
    bad.elements = {vertex};
    WritePly(mesh, bad);
    EXPECT_MENTIONS(ErrorOf([&] { ds->LoadPointCloud(); }),
                    "mesh_semantic.ply: neither a vertex 'label' nor a face 'object_id' property");
  }

  // Without the mesh there is no 3D ground truth.
  fs::remove_all(dir / "room_0" / "habitat");
  EXPECT_FALSE(OpenDataset(options)->HasPointCloud());
  fs::remove_all(dir);
}

TEST(Dataset, ReplicaBadInputNamesTheFile) {
  const fs::path dir = TempDir("replica_bad");
  DatasetOptions options;
  options.path = (dir / "absent").string();
  EXPECT_MENTIONS(ErrorOf([&] { OpenDataset(options); }), "absent");

  options.path = dir.string();
  EXPECT_MENTIONS(ErrorOf([&] { OpenDataset(options); }), "no known dataset layout");

  // Empty rgb folder.
  fs::create_directories(dir / "rgb");
  std::ofstream(dir / "traj_w_c.txt") << "";
  std::string m = ErrorOf([&] { OpenDataset(options); });
  EXPECT_MENTIONS(m, "rgb");
  EXPECT_MENTIONS(m, "empty");

  WriteReplica(dir, 3, 8, 6);
  // A pose line with 15 values.
  std::ofstream(dir / "traj_w_c.txt") << PoseLine(0, 0, 0) << "\n1 0 0 0 0 1 0 0 0 0 1 0 0 0 0\n"
                                      << PoseLine(0, 0, 0) << "\n";
  m = ErrorOf([&] { OpenDataset(options); });
  EXPECT_MENTIONS(m, "traj_w_c.txt: line 2");
  EXPECT_MENTIONS(m, "16 values");
  // Fewer poses than images.
  std::ofstream(dir / "traj_w_c.txt") << PoseLine(0, 0, 0) << "\n";
  m = ErrorOf([&] { OpenDataset(options); });
  EXPECT_MENTIONS(m, "traj_w_c.txt");
  EXPECT_MENTIONS(m, "1 poses for 3 images");
  std::ofstream(dir / "traj_w_c.txt") << PoseLine(0, 0, 0) << "\n" << PoseLine(1, 0, 0) << "\n" << PoseLine(2, 0, 0) << "\n";

  // Depth at another size than its colour image.
  WriteDepthPng(dir / "depth" / "depth_1.png", sdk::DepthImage(4, 3, 1, 1.0f));
  auto ds = OpenDataset(options);
  m = ErrorOf([&] { ds->LoadFrame(1); });
  EXPECT_MENTIONS(m, "depth_1.png");
  EXPECT_MENTIONS(m, "4x3");
  // Instance mask at another size.
  WriteLabelPng(dir / "semantic_instance" / "semantic_instance_2.png", sdk::LabelImage(5, 5, 1));
  EXPECT_MENTIONS(ErrorOf([&] { ds->LoadInstanceMasks(2); }), "semantic_instance_2.png");
  // A truncated colour image.
  const fs::path rgb0 = dir / "rgb" / "rgb_0.png";
  const auto size = fs::file_size(rgb0);
  fs::resize_file(rgb0, size / 2);
  m = ErrorOf([&] { ds->LoadFrame(0); });
  EXPECT_MENTIONS(m, "rgb_0.png");
  EXPECT_MENTIONS(m, "truncated");
  // A depth file missing for one frame.
  WriteImagePng(rgb0, Pattern(8, 6, 0));
  fs::remove(dir / "depth" / "depth_2.png");
  EXPECT_MENTIONS(ErrorOf([&] { OpenDataset(options); }), "depth_2.png");
  fs::remove_all(dir);
}

void WriteMatrix(const fs::path& path, const std::string& values) {
  std::ofstream out(path);
  out << values << "\n";
}

TEST(Dataset, ScanNetDepthAtItsOwnResolutionAndInvalidPosesSkipped) {
  const fs::path dir = TempDir("scannet");
  for (const char* sub : {"color", "depth", "pose", "intrinsic"}) fs::create_directories(dir / sub);
  WriteMatrix(dir / "intrinsic" / "intrinsic_color.txt", "20 0 7.5 0 0 20 5.5 0 0 0 1 0 0 0 0 1");
  WriteMatrix(dir / "intrinsic" / "intrinsic_depth.txt", "10 0 3.5 0 0 10 2.5 0 0 0 1 0 0 0 0 1");
  for (int i = 0; i < 4; ++i) {
    const std::string n = std::to_string(i);
    WriteImagePng(dir / "color" / (n + ".jpg"), Pattern(16, 12, i));
    WriteDepthPng(dir / "depth" / (n + ".png"), sdk::DepthImage(8, 6, 1, 2.0f));
    WriteMatrix(dir / "pose" / (n + ".txt"), i == 2 ? "-inf -inf -inf -inf -inf -inf -inf -inf -inf -inf -inf -inf 0 0 0 1"
                                                   : PoseLine(i, 1, 2));
  }
  std::vector<std::string> warnings;
  auto previous = core::SetLogSink([&](core::LogLevel level, const std::string& m) {
    if (level == core::LogLevel::kWarning) warnings.push_back(m);
  });
  DatasetOptions options;
  options.path = dir.string();
  auto ds = OpenDataset(options);
  core::SetLogSink(previous);
  EXPECT_EQ(ds->layout(), "scannet");
  ASSERT_EQ(ds->size(), 3);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_MENTIONS(warnings[0], "non-finite pose");
  EXPECT_EQ(ds->FilesAt(2).name, "3");
  const sdk::Frame f = ds->LoadFrame(2);
  EXPECT_EQ(f.rgb.width, 16);
  EXPECT_EQ(f.depth.width, 8);
  EXPECT_EQ(f.depth_camera.width, 8);
  EXPECT_DOUBLE_EQ(f.depth_camera.fx, 10);
  EXPECT_DOUBLE_EQ(f.depth_camera.cam_to_world[3], 3);
  EXPECT_NEAR(f.depth.pixels[0], 2.0f, 1e-6);
  // Working resolution halves colour and depth alike.
  options.width = 8;
  options.height = 6;
  ds = OpenDataset(options);
  const sdk::Frame half = ds->LoadFrame(0);
  EXPECT_EQ(half.rgb.width, 8);
  EXPECT_EQ(half.depth.width, 4);
  EXPECT_DOUBLE_EQ(half.camera.fx, 10);
  EXPECT_DOUBLE_EQ(half.camera.cx, 3.5);
  EXPECT_DOUBLE_EQ(half.depth_camera.cx, 1.5);
  EXPECT_EQ(ds->Info().skipped_frames, 1);

  // A pose file with the wrong number of values; a depth image at an unexpected size.
  WriteMatrix(dir / "pose" / "1.txt", "1 0 0 0 0 1 0 0 0 0 1 0");
  std::string m = ErrorOf([&] { OpenDataset(options); });
  EXPECT_MENTIONS(m, "1.txt");
  EXPECT_MENTIONS(m, "found 12");
  WriteMatrix(dir / "pose" / "1.txt", PoseLine(1, 1, 2));
  WriteDepthPng(dir / "depth" / "3.png", sdk::DepthImage(5, 5, 1, 2.0f));
  options.width = options.height = 0;
  ds = OpenDataset(options);
  m = ErrorOf([&] { ds->LoadFrame(2); });
  EXPECT_MENTIONS(m, "3.png");
  EXPECT_MENTIONS(m, "5x5");
  fs::remove_all(dir);
}

TEST(Dataset, ScanNetInstanceGroundTruthFromTheAggregationSegmentsAndMesh) {
  // A scan in ScanNet's layout: six vertices in three over-segments; the annotation groups
  // segments 10 and 30 into object 0 and segment 20 into object 4; the semantic labels.ply beside
  // them must not be read as instances.
  const fs::path dir = TempDir("scannet_instances");
  for (const char* sub : {"color", "pose", "intrinsic"}) fs::create_directories(dir / sub);
  WriteMatrix(dir / "intrinsic" / "intrinsic_color.txt", "20 0 7.5 0 0 20 5.5 0 0 0 1 0 0 0 0 1");
  for (int i = 0; i < 2; ++i) {
    WriteImagePng(dir / "color" / (std::to_string(i) + ".jpg"), Pattern(16, 12, i));
    WriteMatrix(dir / "pose" / (std::to_string(i) + ".txt"), PoseLine(i, 1, 2));
  }
  PlyData mesh;
  PlyElement vertex("vertex", 6);
  vertex.Add<float>("x", {0, 1, 2, 3, 4, 5}).Add<float>("y", {0, 0, 0, 1, 1, 1}).Add<float>("z", {0, 0, 0, 0, 0, 0});
  vertex.Add<std::uint8_t>("red", {10, 20, 30, 40, 50, 60})
      .Add<std::uint8_t>("green", {0, 0, 0, 0, 0, 0})
      .Add<std::uint8_t>("blue", {0, 0, 0, 0, 0, 0});
  PlyElement face("face", 2);
  face.AddList<std::int32_t>("vertex_indices", {0, 1, 3, 1, 2, 4}, 3);
  mesh.elements = {vertex, face};
  WritePly(dir / "scene0001_00_vh_clean_2.ply", mesh);
  std::ofstream(dir / "scene0001_00_vh_clean_2.0.010000.segs.json")
      << R"({"params": {"kThresh": "0.0001"}, "sceneId": "scene0001_00", "segIndices": [10, 10, 20, 20, 30, 40]})";
  std::ofstream(dir / "scene0001_00.aggregation.json")
      << R"({"sceneId": "scannet.scene0001_00", "appId": "Aggregator.v2", "segGroups": [)"
      << R"({"id": 0, "objectId": 0, "segments": [10, 30], "label": "chair"},)"
      << R"({"id": 1, "objectId": 4, "segments": [20], "label": "table"}]})";
  PlyData labels;
  PlyElement semantic("vertex", 1);
  semantic.Add<float>("x", {0}).Add<float>("y", {0}).Add<float>("z", {0}).Add<std::uint16_t>("label", {5});
  labels.elements = {semantic};
  WritePly(dir / "scene0001_00_vh_clean_2.labels.ply", labels);

  DatasetOptions options;
  options.path = dir.string();
  const auto ds = OpenDataset(options);
  ASSERT_TRUE(ds->HasPointCloud());
  const sdk::SegmentedPointCloud cloud = ds->LoadPointCloud();
  ASSERT_EQ(cloud.size(), 6u);
  // objectId + 1 per vertex; segment 40 is in no group: not annotated.
  EXPECT_EQ(cloud.labels, (std::vector<sdk::label_t>{1, 1, 5, 5, 1, 0}));
  EXPECT_FLOAT_EQ(cloud.xyz[3 * 4], 4.0f);
  EXPECT_EQ(cloud.rgb[3 * 5], 60);

  // Bad annotation files name the file and the problem.
  std::ofstream(dir / "scene0001_00_vh_clean_2.0.010000.segs.json") << R"({"segIndices": [10, 10, 20]})";
  EXPECT_MENTIONS(ErrorOf([&] { ds->LoadPointCloud(); }),
                  "scene0001_00_vh_clean_2.0.010000.segs.json: 3 segment indices for the 6 vertices of");
  std::ofstream(dir / "scene0001_00_vh_clean_2.0.010000.segs.json") << R"({"segIndices": [10, 10, 20, 20, 30, 40]})";
  std::ofstream(dir / "scene0001_00.aggregation.json") << R"({"segGroups": [{"objectId": 0, "segments": [99]}]})";
  EXPECT_MENTIONS(ErrorOf([&] { ds->LoadPointCloud(); }),
                  "scene0001_00.aggregation.json: segGroups[0] names segment 99, which no vertex of");
  std::ofstream(dir / "scene0001_00.aggregation.json") << "{not json";
  EXPECT_MENTIONS(ErrorOf([&] { ds->LoadPointCloud(); }), "scene0001_00.aggregation.json: not valid JSON");

  // Without the annotation there is no 3D ground truth (the semantic labels.ply is not instances).
  fs::remove(dir / "scene0001_00.aggregation.json");
  EXPECT_FALSE(OpenDataset(options)->HasPointCloud());
  fs::remove_all(dir);
}

TEST(Dataset, SevenScenesRealSequence) {
  const fs::path dir = fs::path(CCGS_SOURCE_DIR) / ".." / "shared" / "data" / "sevenscenes-50";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "real data not present at " << dir;
  DatasetOptions options;
  options.path = dir.string();
  auto ds = OpenDataset(options);
  EXPECT_EQ(ds->layout(), "scannet");
  EXPECT_EQ(ds->size(), 50);
  const DatasetInfo info = ds->Info();
  EXPECT_EQ(info.width, 640);
  EXPECT_EQ(info.height, 480);
  EXPECT_DOUBLE_EQ(info.fx, 585);
  EXPECT_DOUBLE_EQ(info.cy, 240);
  EXPECT_TRUE(info.has_depth);
  EXPECT_EQ(info.depth_width, 640);
  EXPECT_FALSE(info.has_instance_masks);
  EXPECT_GT(info.path_length, 0.0);
  // What `ccgs info --json` prints for it.
  const nlohmann::json j = nlohmann::json::parse(DatasetInfoJson(info));
  EXPECT_EQ(j["layout"], "scannet");
  EXPECT_EQ(j["frames"], 50);
  EXPECT_EQ(j["resolution"], nlohmann::json::array({640, 480}));
  EXPECT_EQ(j["depth_resolution"], nlohmann::json::array({640, 480}));
  EXPECT_EQ(j["intrinsics"]["fx"], 585.0);
  EXPECT_EQ(j["intrinsics"]["cx"], 320.0);
  EXPECT_EQ(j["depth"], true);
  EXPECT_EQ(j["ground_truth"]["instance_masks"], false);
  EXPECT_EQ(j["ground_truth"]["point_cloud"], false);
  const sdk::Frame f = ds->LoadFrame(10);
  EXPECT_EQ(f.name, "10");
  // Real depth: mostly valid readings between 0.3 and 6 m.
  std::size_t valid = 0;
  for (float d : f.depth.pixels) valid += d > 0.3f && d < 6.0f;
  EXPECT_GT(valid, f.depth.pixels.size() / 2);
  options.width = 320;
  options.height = 240;
  options.stride = 5;
  options.test_every = 8;
  ds = OpenDataset(options);
  EXPECT_EQ(ds->size(), 10);
  EXPECT_EQ(ds->FrameIndices(Split::kTest), (std::vector<int>{0, 8}));
  const sdk::Camera c = ds->CameraAt(1);
  EXPECT_DOUBLE_EQ(c.fx, 292.5);
  EXPECT_DOUBLE_EQ(c.cx, 159.75);
  EXPECT_EQ(ds->LoadFrame(1).depth.width, 320);
}

// A COLMAP model with two images seen by one camera: text or binary.
void WriteColmap(const fs::path& dir, const std::string& model, bool binary, bool masks) {
  fs::create_directories(dir / "sparse" / "0");
  fs::create_directories(dir / "images");
  WriteImagePng(dir / "images" / "b.png", Pattern(10, 8, 1));
  WriteImagePng(dir / "images" / "a.png", Pattern(10, 8, 2));
  if (masks) {
    fs::create_directories(dir / "object_mask");
    WriteLabelPng(dir / "object_mask" / "a.png", sdk::LabelImage(10, 8, 1, 4));
    WriteLabelPng(dir / "object_mask" / "b.png", sdk::LabelImage(10, 8, 1, 5));
  }
  // Image "a": rotation of 90 degrees about z (q = cos45, 0, 0, sin45), t = (1, 2, 3).
  const double h = std::sqrt(0.5);
  if (!binary) {
    std::ofstream cams(dir / "sparse" / "0" / "cameras.txt");
    cams << "# Camera list\n1 " << model << " 10 8 " << (model == "SIMPLE_PINHOLE" ? "12 5 4" : "12 14 5 4") << "\n";
    std::ofstream ims(dir / "sparse" / "0" / "images.txt");
    ims << "# Image list\n# IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME\n";
    ims << "2 1 0 0 0 0 0 0 1 b.png\n\n";
    ims << "1 " << h << " 0 0 " << h << " 1 2 3 1 a.png\n1.5 2.5 -1\n";
    return;
  }
  std::ofstream cams(dir / "sparse" / "0" / "cameras.bin", std::ios::binary);
  auto put = [](std::ofstream& o, auto v) { o.write(reinterpret_cast<const char*>(&v), sizeof(v)); };
  put(cams, std::uint64_t{1});
  put(cams, std::uint32_t{1});
  put(cams, std::int32_t{model == "SIMPLE_PINHOLE" ? 0 : model == "PINHOLE" ? 1 : 5});  // 5: OPENCV_FISHEYE
  put(cams, std::uint64_t{10});
  put(cams, std::uint64_t{8});
  const std::vector<double> params = model == "SIMPLE_PINHOLE" ? std::vector<double>{12, 5, 4}
                                     : model == "PINHOLE"      ? std::vector<double>{12, 14, 5, 4}
                                                               : std::vector<double>(8, 1.0);
  for (double p : params) put(cams, p);
  std::ofstream ims(dir / "sparse" / "0" / "images.bin", std::ios::binary);
  put(ims, std::uint64_t{2});
  auto image = [&](std::uint32_t id, std::array<double, 7> qt, const std::string& name, int points) {
    put(ims, id);
    for (double v : qt) put(ims, v);
    put(ims, std::uint32_t{1});
    ims.write(name.c_str(), static_cast<std::streamsize>(name.size() + 1));
    put(ims, static_cast<std::uint64_t>(points));
    for (int p = 0; p < points; ++p) {
      put(ims, 1.0);
      put(ims, 2.0);
      put(ims, std::int64_t{-1});
    }
  };
  image(1, {h, 0, 0, h, 1, 2, 3}, "a.png", 3);
  image(2, {1, 0, 0, 0, 0, 0, 0}, "b.png", 0);
}

void ExpectColmap(const fs::path& dir, bool simple) {
  DatasetOptions options;
  options.path = dir.string();
  options.test_every = 2;
  auto ds = OpenDataset(options);
  EXPECT_EQ(ds->layout(), "colmap");
  ASSERT_EQ(ds->size(), 2);
  const sdk::Frame a = ds->LoadFrame(0);  // sorted by name
  EXPECT_EQ(a.name, "a");
  EXPECT_EQ(a.rgb.pixels, Pattern(10, 8, 2).pixels);
  EXPECT_DOUBLE_EQ(a.camera.fx, 12);
  EXPECT_DOUBLE_EQ(a.camera.fy, simple ? 12 : 14);
  EXPECT_DOUBLE_EQ(a.camera.cx, 4.5);  // COLMAP's 5 with pixel centres at +0.5
  EXPECT_DOUBLE_EQ(a.camera.cy, 3.5);
  // World-to-camera R = Rz(90), t = (1, 2, 3): the camera centre is -R^T t = (-2, 1, -3).
  EXPECT_NEAR(a.camera.cam_to_world[3], -2, 1e-12);
  EXPECT_NEAR(a.camera.cam_to_world[7], 1, 1e-12);
  EXPECT_NEAR(a.camera.cam_to_world[11], -3, 1e-12);
  // Camera-to-world rotation is R^T: its first column is R's first row (0, 1, 0)... transposed.
  EXPECT_NEAR(a.camera.cam_to_world[0], 0, 1e-12);
  EXPECT_NEAR(a.camera.cam_to_world[1], 1, 1e-12);
  EXPECT_NEAR(a.camera.cam_to_world[4], -1, 1e-12);
  EXPECT_TRUE(a.depth.empty());
  EXPECT_EQ(ds->FrameIndices(Split::kTest), (std::vector<int>{0}));
  const DatasetInfo info = ds->Info();
  EXPECT_EQ(info.width, 10);
  EXPECT_EQ(info.height, 8);
  EXPECT_FALSE(info.has_depth);
  const nlohmann::json j = nlohmann::json::parse(DatasetInfoJson(info));
  EXPECT_EQ(j["layout"], "colmap");
  EXPECT_EQ(j["frames"], 2);
  EXPECT_EQ(j["test_frames"], 1);
  EXPECT_EQ(j["resolution"], nlohmann::json::array({10, 8}));
  EXPECT_EQ(j["intrinsics"]["fx"], 12.0);
  EXPECT_EQ(j["intrinsics"]["cy"], 3.5);
  EXPECT_EQ(j["depth"], false);
  EXPECT_EQ(j["ground_truth"]["instance_masks"], true);
  EXPECT_EQ(j["ground_truth"]["semantic_classes"], false);
  EXPECT_EQ(j["camera_path"]["length"], info.path_length);
  EXPECT_NEAR(info.path_length, std::sqrt(4.0 + 1.0 + 9.0), 1e-9);  // from (-2, 1, -3) to the origin
}

TEST(Dataset, ColmapTextAndBinaryModels) {
  for (bool binary : {false, true}) {
    for (const char* model : {"PINHOLE", "SIMPLE_PINHOLE"}) {
      const fs::path dir = TempDir(std::string("colmap_") + model + (binary ? "_bin" : "_txt"));
      WriteColmap(dir, model, binary, true);
      SCOPED_TRACE(dir.string());
      ExpectColmap(dir, std::string(model) == "SIMPLE_PINHOLE");
      DatasetOptions options;
      options.path = dir.string();
      auto ds = OpenDataset(options);
      ASSERT_TRUE(ds->HasInstanceMasks());
      const sdk::MaskSet masks = ds->LoadInstanceMasks(1);
      ASSERT_EQ(masks.masks.size(), 1u);
      EXPECT_EQ(masks.masks[0].id, 5);
      EXPECT_EQ(masks.masks[0].area, 80);
      fs::remove_all(dir);
    }
  }
}

TEST(Dataset, ColmapBadInputNamesTheFile) {
  for (bool binary : {false, true}) {
    const fs::path dir = TempDir(binary ? "colmap_bad_bin" : "colmap_bad_txt");
    WriteColmap(dir, "OPENCV_FISHEYE", binary, false);
    DatasetOptions options;
    options.path = dir.string();
    std::string m = ErrorOf([&] { OpenDataset(options); });
    EXPECT_MENTIONS(m, binary ? "cameras.bin: camera 1 uses the OPENCV_FISHEYE model, a fisheye model"
                              : "cameras.txt: camera 1 uses the OPENCV_FISHEYE model, a fisheye model");
    EXPECT_MENTIONS(m, "supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV");
    fs::remove_all(dir);
  }
  const fs::path dir = TempDir("colmap_bad");
  WriteColmap(dir, "PINHOLE", false, true);
  DatasetOptions options;
  options.path = dir.string();
  WriteLabelPng(dir / "object_mask" / "b.png", sdk::LabelImage(5, 4, 1, 5));
  auto ds = OpenDataset(options);
  EXPECT_MENTIONS(ErrorOf([&] { ds->LoadInstanceMasks(1); }), "object_mask/b.png");
  // An image whose size disagrees with its camera.
  WriteImagePng(dir / "images" / "a.png", Pattern(12, 8, 2));
  std::string size_message = ErrorOf([&] { ds->LoadFrame(0); });
  EXPECT_MENTIONS(size_message, "images/a.png");
  EXPECT_MENTIONS(size_message, "12x8");
  fs::remove(dir / "images" / "a.png");
  EXPECT_MENTIONS(ErrorOf([&] { OpenDataset(options); }), "images/a.png");
  std::ofstream(dir / "sparse" / "0" / "images.txt") << "# nothing registered\n";
  std::string m = ErrorOf([&] { OpenDataset(options); });
  EXPECT_MENTIONS(m, "images.txt");
  EXPECT_MENTIONS(m, "empty");
  std::ofstream(dir / "sparse" / "0" / "images.txt") << "1 1 0 0 0 1 2 a.png\n\n";
  EXPECT_MENTIONS(ErrorOf([&] { OpenDataset(options); }), "images.txt: line 1");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::io
