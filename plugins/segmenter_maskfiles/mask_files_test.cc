#include "plugins/segmenter_maskfiles/mask_files.h"

#include <gtest/gtest.h>

#include <fstream>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/image_io.h"
#include "tests/support/temp_dir.h"

namespace ccgs::segmenter_maskfiles {
namespace {

namespace fs = std::filesystem;

class MaskFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    frame_.index = 2;
    frame_.name = "rgb_2";
    frame_.camera.width = 6;
    frame_.camera.height = 4;
  }
  // A binary mask PNG covering the box [x0, x1) x [y0, y1).
  static void WriteBinary(const fs::path& path, int x0, int y0, int x1, int y1) {
    sdk::LabelImage m(6, 4, 1, 0);
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) m.pixels[y * 6 + x] = 255;
    }
    io::WriteLabelPng(path, m);
  }
  test_support::TempDir temp_{"mask_files"};
  fs::path dir_ = temp_.path();
  sdk::Frame frame_;
};

TEST_F(MaskFiles, SamFolderPutsSmallerMasksOnTop) {
  const fs::path folder = dir_ / "rgb_2";
  fs::create_directories(folder);
  WriteBinary(folder / "0.png", 0, 0, 6, 4);  // the whole image
  WriteBinary(folder / "1.png", 1, 1, 3, 3);  // a part inside it
  std::ofstream(folder / "metadata.csv") << "id,area,bbox_x0,bbox_y0,bbox_w,bbox_h,point_input_x,point_input_y,"
                                            "predicted_iou,stability_score\n"
                                         << "1,4,1,1,2,2,1,1,0.8,0.9\n0,24,0,0,6,4,0,0,0.95,0.97\n";
  const sdk::MaskSet set = ReadFrameMasks(frame_, dir_);
  ASSERT_EQ(set.masks.size(), 2u);
  const sdk::label_t whole = set.labels.pixels[0], part = set.labels.pixels[1 * 6 + 1];
  EXPECT_NE(whole, part);
  EXPECT_EQ(set.labels.pixels[2 * 6 + 2], part);
  EXPECT_EQ(set.labels.pixels[3 * 6 + 5], whole);
  for (const auto& info : set.masks) {
    EXPECT_EQ(info.area, info.id == part ? 4 : 20);
    EXPECT_FLOAT_EQ(info.score, info.id == part ? 0.8f : 0.95f);
  }
}

TEST_F(MaskFiles, IdPngByIndexResizedWithAWarning) {
  sdk::LabelImage ids(3, 2, 1, 0);
  ids.pixels = {7, 7, 9, 0, 9, 9};
  io::WriteLabelPng(dir_ / "2.png", ids);
  std::vector<std::string> warnings;
  core::LogSink old = core::SetLogSink([&](core::LogLevel, const std::string& m) { warnings.push_back(m); });
  const sdk::MaskSet set = ReadFrameMasks(frame_, dir_);
  core::SetLogSink(old);
  ASSERT_EQ(set.labels.width, 6);
  ASSERT_EQ(set.labels.height, 4);
  EXPECT_EQ(set.labels.pixels[0], 7);
  EXPECT_EQ(set.labels.pixels[3 * 6 + 5], 9);
  ASSERT_EQ(set.masks.size(), 2u);
  EXPECT_EQ(set.masks[0].id, 7);
  EXPECT_EQ(set.masks[0].area + set.masks[1].area, 20);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("resized to the frame's 6x4"), std::string::npos);
}

TEST_F(MaskFiles, MissingAndBadFilesNameThePlace) {
  try {
    ReadFrameMasks(frame_, dir_);
    FAIL() << "no error";
  } catch (const ccgs::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rgb_2.png"), std::string::npos) << e.what();
  }
  fs::create_directories(dir_ / "rgb_2");
  std::ofstream(dir_ / "rgb_2" / "metadata.csv") << "id,area\n5,10\n";
  try {
    ReadFrameMasks(frame_, dir_);
    FAIL() << "no error";
  } catch (const ccgs::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("5.png"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ccgs::segmenter_maskfiles
