#include "framework/stages/stage_store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "framework/core/check.h"

namespace ccgs::stages {
namespace {
namespace fs = std::filesystem;

sdk::Frame MakeFrame(int index, int w, int h, bool depth) {
  sdk::Frame f;
  f.index = index;
  f.name = "frame_" + std::to_string(index);
  f.camera.width = w;
  f.camera.height = h;
  f.camera.fx = f.camera.fy = 100 + index;
  f.camera.cx = w / 2.0;
  f.camera.cy = h / 2.0;
  f.camera.cam_to_world[3] = 0.5 * index;
  f.rgb = sdk::ImageRgb8(w, h, 3);
  for (std::size_t i = 0; i < f.rgb.pixels.size(); ++i) f.rgb.pixels[i] = static_cast<std::uint8_t>(i * 7 + index);
  if (depth) {
    f.depth_camera = f.camera;
    f.depth = sdk::DepthImage(w, h, 1);
    for (std::size_t i = 0; i < f.depth.pixels.size(); ++i) f.depth.pixels[i] = 1.0f + 0.01f * i;
  }
  return f;
}

OptimiserInput MakeInput() {
  OptimiserInput in;
  Fingerprint fp;
  fp.Add("dataset", "/data/room");
  fp.Add("segmenter", "org.ccgs.segmenter.rgbd");
  in.fingerprint = fp.Hex();
  in.fingerprint_parts = fp.parts();
  for (int i = 0; i < 3; ++i) {
    in.frames.push_back(MakeFrame(i, 8, 6, i != 1));
    sdk::MaskSet ms;
    ms.frame = i;
    ms.labels = sdk::LabelImage(8, 6, 1);
    for (int p = 0; p < 48; ++p) ms.labels.pixels[p] = p < 20 ? 0 : (p < 30 ? 3 : 7);
    ms.masks = {{3, 0.9f, 10}, {7, 0.5f, 18}};
    in.masks.push_back(ms);
  }
  in.held_out.push_back(MakeFrame(9, 8, 6, true));
  in.cloud.xyz = {0, 1, 2, 3, 4, 5};
  in.cloud.rgb = {10, 20, 30, 40, 50, 60};
  in.cloud.labels = {3, 7};
  in.optimiser_plugin = "org.ccgs.optimizer.ccgs";
  in.optimiser_options = {{"iterations", "300"}, {"device", "cpu"}};
  return in;
}

class StageStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ccgs_stage_store_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST(Fingerprint, LengthPrefixedPartsDoNotCollideAndOrderMatters) {
  Fingerprint a, b, c;
  a.Add("k", "ab");
  a.Add("x", "c");
  b.Add("k", "a");
  b.Add("bx", "c");
  c.Add("x", "c");
  c.Add("k", "ab");
  EXPECT_NE(a.Hex(), b.Hex());
  EXPECT_NE(a.Hex(), c.Hex());
  EXPECT_EQ(a.Hex().size(), 16u);
  EXPECT_EQ(Fnv1a64Hex(""), "cbf29ce484222325");  // the FNV-1a 64 offset basis
  EXPECT_EQ(Fnv1a64Hex("a"), "af63dc4c8601ec8c");  // the published test vector
}

TEST_F(StageStoreTest, RoundTripKeepsEveryArrayAndCamera) {
  const OptimiserInput in = MakeInput();
  WriteOptimiserInput(dir_, in);
  EXPECT_EQ(StoredFingerprint(dir_), in.fingerprint);
  const OptimiserInput out = ReadOptimiserInput(dir_);
  EXPECT_EQ(out.fingerprint, in.fingerprint);
  EXPECT_EQ(out.fingerprint_parts, in.fingerprint_parts);
  EXPECT_EQ(out.optimiser_plugin, in.optimiser_plugin);
  EXPECT_EQ(out.optimiser_options, in.optimiser_options);
  ASSERT_EQ(out.frames.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(out.frames[i].name, in.frames[i].name);
    EXPECT_EQ(out.frames[i].index, in.frames[i].index);
    EXPECT_EQ(out.frames[i].camera.fx, in.frames[i].camera.fx);
    EXPECT_EQ(out.frames[i].camera.cam_to_world, in.frames[i].camera.cam_to_world);
    EXPECT_EQ(out.frames[i].rgb.pixels, in.frames[i].rgb.pixels);
    EXPECT_EQ(out.frames[i].depth.pixels, in.frames[i].depth.pixels);
    EXPECT_EQ(out.masks[i].labels.pixels, in.masks[i].labels.pixels);
    ASSERT_EQ(out.masks[i].masks.size(), 2u);
    EXPECT_EQ(out.masks[i].masks[1].id, 7);
    EXPECT_FLOAT_EQ(out.masks[i].masks[1].score, 0.5f);
    EXPECT_EQ(out.masks[i].masks[1].area, 18);
  }
  EXPECT_TRUE(out.frames[1].depth.empty());
  ASSERT_EQ(out.held_out.size(), 1u);
  EXPECT_EQ(out.held_out[0].rgb.pixels, in.held_out[0].rgb.pixels);
  EXPECT_TRUE(out.held_out[0].depth.empty());  // held-out views keep camera and RGB only
  EXPECT_EQ(out.cloud.xyz, in.cloud.xyz);
  EXPECT_EQ(out.cloud.rgb, in.cloud.rgb);
  EXPECT_EQ(out.cloud.labels, in.cloud.labels);
}

void ExpectInputError(const fs::path& dir, const std::string& needle) {
  try {
    ReadOptimiserInput(dir);
    ADD_FAILURE() << "no error; expected one containing '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST_F(StageStoreTest, DamagedOrTruncatedFilesAreRefusedNamingTheFile) {
  WriteOptimiserInput(dir_, MakeInput());
  const fs::path labels = dir_ / "optimise_input" / "train_00001.labels.i32";
  {
    std::fstream f(labels, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(4);
    f.put('\x55');
  }
  ExpectInputError(dir_, "train_00001.labels.i32: checksum");
  fs::resize_file(labels, 10);
  ExpectInputError(dir_, "train_00001.labels.i32: 10 bytes, the manifest says 192");
  fs::remove(labels);
  ExpectInputError(dir_, "train_00001.labels.i32: missing");
}

TEST_F(StageStoreTest, NoManifestMeansNothingStoredAndOtherVersionsAreRefused) {
  EXPECT_EQ(StoredFingerprint(dir_), "");
  ExpectInputError(dir_, "optimise_input.json: no stage manifest here");
  WriteOptimiserInput(dir_, MakeInput());
  std::ifstream in(dir_ / "optimise_input.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("\"version\": 1");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "\"version\": 2");
  std::ofstream(dir_ / "optimise_input.json") << text;
  ExpectInputError(dir_, "stage format version 2; this build reads version 1");
  EXPECT_EQ(StoredFingerprint(dir_), "");
}

TEST_F(StageStoreTest, AManifestCannotNameAFileOutsideTheFolder) {
  WriteOptimiserInput(dir_, MakeInput());
  std::ifstream in(dir_ / "optimise_input.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from = "optimise_input/cloud.xyz.f32";
  text.replace(text.find(from), from.size(), "../../etc/passwd");
  std::ofstream(dir_ / "optimise_input.json") << text;
  ExpectInputError(dir_, "names a file outside the stage folder");
}

}  // namespace
}  // namespace ccgs::stages
