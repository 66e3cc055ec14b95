#include "framework/pipeline/stage_contract.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "framework/core/check.h"
#include "framework/io/limits.h"

namespace ccgs::pipeline {
namespace {

const StageOf kBy{"segment", "org.example.segmenter"};

sdk::Frame FrameOf(int w, int h) {
  sdk::Frame f;
  f.index = 3;
  f.name = "rgb_3";
  f.rgb = sdk::ImageRgb8(w, h, 3);
  return f;
}

// A 4x2 label image with ids 2 (3 pixels) and 5 (1 pixel), listed correctly.
sdk::MaskSet GoodMasks() {
  sdk::MaskSet m;
  m.labels = sdk::LabelImage(4, 2, 1, 0);
  m.labels.pixels = {2, 2, 0, 0, 2, 0, 5, 0};
  m.masks = {{2, 0.9f, 3}, {5, 1.0f, 1}};
  return m;
}

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(StageContract, AcceptsAGoodMaskSetAndAnEmptyOne) {
  EXPECT_EQ(ErrorOf([] { CheckMaskSet(GoodMasks(), FrameOf(4, 2), kBy); }), "(no error)");
  sdk::MaskSet empty;
  empty.labels = sdk::LabelImage(4, 2, 1, 0);
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(empty, FrameOf(4, 2), kBy); }), "(no error)");
}

TEST(StageContract, MaskViolationsNameTheStagePluginAndFrame) {
  const std::string at = "segment stage (org.example.segmenter): frame rgb_3: ";
  EXPECT_EQ(ErrorOf([] { CheckMaskSet(GoodMasks(), FrameOf(5, 2), kBy); }),
            at + "masks are 4x2x1, the frame is 5x2x1");
  sdk::MaskSet m = GoodMasks();
  m.labels.pixels[3] = -7;
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(m, FrameOf(4, 2), kBy); }), at + "negative id -7 at pixel (3, 0)");
  m = GoodMasks();
  m.masks[0].area = 4;
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(m, FrameOf(4, 2), kBy); }), at + "mask 2 has area 4 in the list, 3 pixels");
  m = GoodMasks();
  m.masks.push_back({9, 1.0f, 1});
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(m, FrameOf(4, 2), kBy); }),
            at + "mask list names id 9, which no pixel carries");
  m = GoodMasks();
  m.masks.pop_back();
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(m, FrameOf(4, 2), kBy); }), at + "2 ids in the label image, 1 in the mask list");
  m = GoodMasks();
  std::swap(m.masks[0], m.masks[1]);
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(m, FrameOf(4, 2), kBy); }),
            at + "mask list id 2 is not above the one before it (5): ids must be > 0, ascending, each once");
  m = GoodMasks();
  m.masks[1].score = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(m, FrameOf(4, 2), kBy); }), at + "mask 5 has score nan, not in [0, 1]");
}

// From any segmenter, not only mask files: one mask more than the limit is refused as bad input.
TEST(StageContract, MoreMasksThanTheLimitPerFrameAreRefused) {
  const auto masks_of = [](std::uint64_t count) {
    sdk::MaskSet m;
    m.labels = sdk::LabelImage(64, 64, 1, 0);
    for (std::uint64_t i = 0; i < count; ++i) {
      m.labels.pixels[i] = static_cast<sdk::label_t>(i + 1);
      m.masks.push_back({static_cast<sdk::label_t>(i + 1), 1.0f, 1});
    }
    return m;
  };
  const std::uint64_t limit = io::Limits().max_masks_per_frame;
  ASSERT_LT(limit, 4096u) << "the test's 64x64 frame holds at most 4096 masks";
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(masks_of(limit), FrameOf(64, 64), kBy); }), "(no error)");
  EXPECT_THROW(CheckMaskSet(masks_of(limit + 1), FrameOf(64, 64), kBy), InputError);
  EXPECT_EQ(ErrorOf([&] { CheckMaskSet(masks_of(limit + 1), FrameOf(64, 64), kBy); }),
            "segment stage (org.example.segmenter): frame rgb_3: " + std::to_string(limit + 1) +
                " masks, above the limit of " + std::to_string(limit) +
                " per frame (raise it with CCGS_MAX_MASKS_PER_FRAME)");
}

TEST(StageContract, PointmapsNeedTheirSizesAndFiniteConfidentPoints) {
  const StageOf by{"pointmap", "org.example.pointmap"};
  sdk::Pointmap p;
  p.width = 2;
  p.height = 1;
  p.xyz = {0, 0, 1, std::nanf(""), 0, 0};
  p.confidence = {1, 0};
  EXPECT_EQ(ErrorOf([&] { CheckPointmap(p, FrameOf(2, 1), by); }), "(no error)");  // NaN where confidence is 0
  p.confidence[1] = 0.5f;
  EXPECT_EQ(ErrorOf([&] { CheckPointmap(p, FrameOf(2, 1), by); }),
            "pointmap stage (org.example.pointmap): pointmap of frame rgb_3: non-finite point at pixel 1 of "
            "confidence 0.5");
  p.confidence = {1, -1};
  EXPECT_EQ(ErrorOf([&] { CheckPointmap(p, FrameOf(2, 1), by); }),
            "pointmap stage (org.example.pointmap): pointmap of frame rgb_3: confidence -1 at pixel 1 (must be "
            "finite, >= 0)");
  p.confidence = {1};
  EXPECT_EQ(ErrorOf([&] { CheckPointmap(p, FrameOf(2, 1), by); }),
            "pointmap stage (org.example.pointmap): pointmap of frame rgb_3: 6 xyz values and 1 confidences for 2x1 "
            "pixels (expected 6 and 2)");
}

TEST(StageContract, AssociationCloudLabelsMustBeIdsOfTheMasks) {
  const StageOf by{"associate", "org.example.associator"};
  sdk::AssociationResult r;
  r.masks = {GoodMasks()};
  r.cloud.xyz = {0, 0, 1, 1, 0, 1};
  r.cloud.rgb = {0, 0, 0, 9, 9, 9};
  r.cloud.labels = {5, 0};
  const sdk::Frame frames[] = {FrameOf(4, 2)};
  EXPECT_EQ(ErrorOf([&] { CheckAssociation(r, frames, by); }), "(no error)");
  r.cloud.labels[1] = 4;
  EXPECT_EQ(ErrorOf([&] { CheckAssociation(r, frames, by); }),
            "associate stage (org.example.associator): segmented point cloud: point 1 has label 4, which no mask of "
            "the sequence uses");
  r.cloud.labels.pop_back();
  EXPECT_EQ(ErrorOf([&] { CheckAssociation(r, frames, by); }),
            "associate stage (org.example.associator): segmented point cloud: 6 xyz, 6 rgb values and 1 labels "
            "(expected 3:3:1)");
  r.masks.clear();
  EXPECT_EQ(ErrorOf([&] { CheckAssociation(r, frames, by); }),
            "associate stage (org.example.associator): result: 0 mask sets for 1 frames");
}

TEST(StageContract, AFieldWithNonFiniteParametersIsRefused) {
  const StageOf by{"optimise", "org.example.optimizer"};
  sdk::GaussianField f;
  f.identity_dim = 0;
  f.means = {0, 0, 0, 1, 1, 1};
  f.log_scales = {0, 0, 0, 0, 0, 0};
  f.rotations = {1, 0, 0, 0, 1, 0, 0, 0};
  f.opacity_logits = {0, 0};
  f.sh = {0, 0, 0, 0, 0, 0};
  f.labels = {1, 2};
  EXPECT_EQ(ErrorOf([&] { CheckField(f, by); }), "(no error)");
  f.log_scales[4] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(ErrorOf([&] { CheckField(f, by); }),
            "optimise stage (org.example.optimizer): field: 1 of 2 Gaussians have a NaN or infinite parameter (first "
            "in row 1)");
  f.labels.pop_back();
  EXPECT_EQ(ErrorOf([&] { CheckField(f, by); }),
            "optimise stage (org.example.optimizer): field: labels holds 1 values, expected 2 for 2 Gaussians");
}

}  // namespace
}  // namespace ccgs::pipeline
