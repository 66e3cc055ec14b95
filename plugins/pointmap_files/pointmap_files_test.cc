#include "plugins/pointmap_files/pointmap_files.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/npy.h"
#include "tests/support/temp_dir.h"

namespace ccgs::pointmap_files {
namespace {

namespace fs = std::filesystem;

class PointmapFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    frame_.index = 3;
    frame_.name = "frame_0003";
    frame_.camera.width = 4;
    frame_.camera.height = 2;
  }
  // Point of pixel (x, y) is (x, y, 10 + x + y).
  void WritePoints(const std::string& stem, int w, int h) {
    std::vector<float> xyz;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) xyz.insert(xyz.end(), {float(x), float(y), float(10 + x + y)});
    }
    io::WriteNpy(dir_ / (stem + ".npy"), xyz, {h, w, 3});
  }
  test_support::TempDir temp_{"pointmap_files"};
  fs::path dir_ = temp_.path();
  sdk::Frame frame_;
};

TEST_F(PointmapFiles, ReadsPointsAndConfidenceByFrameName) {
  WritePoints("frame_0003", 4, 2);
  io::WriteNpy(dir_ / "frame_0003_conf.npy", std::vector<float>{0, 1, 2, 3, 4, 5, 6, 7}, {2, 4});
  const sdk::Pointmap pm = ReadFramePointmap(frame_, {dir_, 1.5});
  ASSERT_EQ(pm.width, 4);
  ASSERT_EQ(pm.height, 2);
  EXPECT_EQ(pm.frame, 3);
  EXPECT_FLOAT_EQ(pm.xyz[(1 * 4 + 2) * 3 + 2], 13.0f);
  EXPECT_FLOAT_EQ(pm.confidence[1], 0.0f);  // 1 <= min_confidence
  EXPECT_FLOAT_EQ(pm.confidence[7], 7.0f);
}

TEST_F(PointmapFiles, FallsBackToIndexAndResizesWithAWarning) {
  WritePoints("3", 2, 1);  // half the frame's resolution
  std::vector<std::string> warnings;
  core::LogSink old = core::SetLogSink([&](core::LogLevel, const std::string& m) { warnings.push_back(m); });
  const sdk::Pointmap pm = ReadFramePointmap(frame_, {dir_, 0});
  core::SetLogSink(old);
  ASSERT_EQ(pm.width, 4);
  EXPECT_FLOAT_EQ(pm.xyz[0 * 3], 0.0f);
  EXPECT_FLOAT_EQ(pm.xyz[3 * 3], 1.0f);  // pixel 3 of the frame samples pixel 1 of the file
  EXPECT_FLOAT_EQ(pm.confidence[5], 1.0f);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("resized"), std::string::npos);
}

TEST_F(PointmapFiles, NonFinitePointsGetZeroConfidence) {
  std::vector<float> xyz(4 * 2 * 3, 1.0f);
  xyz[0] = std::nanf("");
  xyz[5 * 3 + 2] = INFINITY;
  io::WriteNpy(dir_ / "frame_0003.npy", xyz, {2, 4, 3});
  std::vector<std::string> warnings;
  core::LogSink old = core::SetLogSink([&](core::LogLevel, const std::string& m) { warnings.push_back(m); });
  const sdk::Pointmap pm = ReadFramePointmap(frame_, {dir_, 0});
  core::SetLogSink(old);
  EXPECT_EQ(pm.confidence[0], 0.0f);
  EXPECT_EQ(pm.confidence[5], 0.0f);
  EXPECT_EQ(pm.confidence[1], 1.0f);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("2 points are NaN or infinite"), std::string::npos);
}

TEST_F(PointmapFiles, BadFilesNameTheFile) {
  EXPECT_THROW(ReadFramePointmap(frame_, {dir_, 0}), ccgs::InputError);
  io::WriteNpy(dir_ / "frame_0003.npy", std::vector<float>(8, 0.0f), {2, 4});
  try {
    ReadFramePointmap(frame_, {dir_, 0});
    FAIL() << "no error";
  } catch (const ccgs::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame_0003.npy: expected shape (H, W, 3)"), std::string::npos) << e.what();
  }
  WritePoints("frame_0003", 4, 2);
  io::WriteNpy(dir_ / "frame_0003_conf.npy", std::vector<float>(3, 1.0f), {3});
  EXPECT_THROW(ReadFramePointmap(frame_, {dir_, 0}), ccgs::InputError);
}

TEST_F(PointmapFiles, TheDust3rExportScriptWritesWhatThePluginReads) {
  // scripts/export_dust3r_pointmaps.py, run by Debian's python3 (python3-numpy, scripts/bootstrap)
  // against a stand-in for DUSt3R (testdata/fake_dust3r:
  // the same modules and calls, a fabricated global-alignment result: image i, pixel (x, y) ->
  // (x, y, 10 + i) moved by its preset pose, confidence 1 + i, NaN at (0, 0) of image 1).
  const fs::path images = dir_ / "images", out = dir_ / "pointmaps";
  fs::create_directories(images);
  for (const char* name : {"frame_10.png", "frame_2.png", "frame_1.png"}) std::ofstream(images / name) << "";
  std::ofstream(dir_ / "traj.txt") << "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n"
                                   << "1 0 0 5 0 1 0 0 0 0 1 0 0 0 0 1\n"
                                   << "1 0 0 0 0 1 0 2 0 0 1 0 0 0 0 1\n";
  const std::string source(CCGS_SOURCE_DIR);
  const std::string command = "PYTHONPATH=" + source + "/plugins/pointmap_files/testdata/fake_dust3r /usr/bin/python3 " +
                              source + "/scripts/export_dust3r_pointmaps.py --device cpu --images " +
                              images.string() + " --out " + out.string() + " --poses " + (dir_ / "traj.txt").string() +
                              " > " + (dir_ / "script.log").string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << [&] {
    std::ifstream log(dir_ / "script.log");
    return std::string(std::istreambuf_iterator<char>(log), {});
  }();
  for (const char* name : {"frame_1.npy", "frame_1_conf.npy", "frame_2.npy", "frame_10.npy", "frame_10_conf.npy"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  int temporary = 0;
  for (const auto& entry : fs::directory_iterator(out)) temporary += entry.path().filename().string()[0] == '.';
  EXPECT_EQ(temporary, 0) << "temporary files left behind";
  PointmapFilesOptions options;
  options.dir = out;
  // Natural order: frame_1, frame_2, frame_10 are images 0, 1, 2 with poses 0, 1, 2.
  const struct {
    const char* name;
    float z, dx, dy, confidence;
  } expected[] = {{"frame_1", 10, 0, 0, 1}, {"frame_2", 11, 5, 0, 2}, {"frame_10", 12, 0, 2, 3}};
  for (const auto& e : expected) {
    sdk::Frame frame;
    frame.index = 0;
    frame.name = e.name;
    frame.camera.width = 6;
    frame.camera.height = 4;
    const sdk::Pointmap p = ReadFramePointmap(frame, options);
    ASSERT_EQ(p.width, 6);
    ASSERT_EQ(p.height, 4);
    const std::size_t pixel = 3 * 6 + 5;  // (x 5, y 3)
    EXPECT_FLOAT_EQ(p.xyz[pixel * 3], 5 + e.dx) << e.name;
    EXPECT_FLOAT_EQ(p.xyz[pixel * 3 + 1], 3 + e.dy) << e.name;
    EXPECT_FLOAT_EQ(p.xyz[pixel * 3 + 2], e.z) << e.name;
    EXPECT_FLOAT_EQ(p.confidence[pixel], e.confidence) << e.name;
  }
  sdk::Frame second;
  second.name = "frame_2";
  second.camera.width = 6;
  second.camera.height = 4;
  EXPECT_EQ(ReadFramePointmap(second, options).confidence[0], 0.0f) << "a NaN point is unusable";
}

}  // namespace
}  // namespace ccgs::pointmap_files
