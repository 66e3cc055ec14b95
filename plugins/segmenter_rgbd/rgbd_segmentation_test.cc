#include "plugins/segmenter_rgbd/rgbd_segmentation.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "framework/core/check.h"
#include "framework/eval/mask_metrics.h"
#include "tests/support/box_room.h"

namespace ccgs::segmenter_rgbd {
namespace {

using test_support::BoxRoom;
using test_support::RenderBoxRoom;

TEST(RgbdSegmentation, SeparatesTheObjectsOfTheBoxRoom) {
  const BoxRoom room = RenderBoxRoom({160, 120, 6});
  std::vector<sdk::LabelImage> pred;
  RgbdSegmentationOptions o;
  if (std::getenv("K")) o.k = std::atof(std::getenv("K"));
  if (std::getenv("DS")) o.depth_scale = std::atof(std::getenv("DS"));
  if (std::getenv("NW")) o.normal_weight = std::atof(std::getenv("NW"));
  for (const auto& f : room.frames) {
    pred.push_back(SegmentRgbd(f, o));
    std::printf("regions %zu gt %zu\n", std::set<sdk::label_t>(pred.back().pixels.begin(), pred.back().pixels.end()).size(),
                std::set<sdk::label_t>(room.instances[f.index].pixels.begin(), room.instances[f.index].pixels.end()).size());
  }
  const eval::MaskScores s = eval::ScoreMasks(pred, room.instances);
  std::printf("box room: per-view mIoU %.3f\n", s.miou_s);
  EXPECT_GT(s.miou_s, 0.8);
}

TEST(RgbdSegmentation, DepthAloneSplitsUniformColour) {
  // One colour everywhere; the right half is a step 1 m closer.
  sdk::Frame f;
  f.index = 0;
  f.camera = {40, 20, 20, 20, 19.5, 9.5, {}};
  f.rgb = sdk::ImageRgb8(40, 20, 3, 128);
  f.depth = sdk::DepthImage(40, 20, 1, 3.0f);
  for (int y = 0; y < 20; ++y) {
    for (int x = 20; x < 40; ++x) f.depth.pixels[y * 40 + x] = 2.0f;
  }
  const sdk::LabelImage l = SegmentRgbd(f, {});
  EXPECT_NE(l.pixels[5 * 40 + 5], l.pixels[5 * 40 + 35]);
  EXPECT_EQ(l.pixels[5 * 40 + 5], l.pixels[15 * 40 + 15]);
  EXPECT_EQ(std::set<sdk::label_t>(l.pixels.begin(), l.pixels.end()).size(), 2u);
  // Without depth the frame is one region; small regions are merged away.
  f.depth = {};
  const sdk::LabelImage c = SegmentRgbd(f, {});
  EXPECT_EQ(std::set<sdk::label_t>(c.pixels.begin(), c.pixels.end()).size(), 1u);
  RgbdSegmentationOptions bad;
  bad.k = -1;
  EXPECT_THROW(SegmentRgbd(f, bad), std::invalid_argument);
  f.rgb = {};
  EXPECT_THROW(SegmentRgbd(f, {}), ccgs::InputError);
}

}  // namespace
}  // namespace ccgs::segmenter_rgbd
