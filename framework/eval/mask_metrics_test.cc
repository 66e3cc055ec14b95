#include "framework/eval/mask_metrics.h"

#include <gtest/gtest.h>

#include "framework/core/check.h"

namespace ccgs::eval {
namespace {

using sdk::LabelImage;

// A 4x2 image from a row-major list.
LabelImage Labels(std::vector<sdk::label_t> values, int width = 4) {
  LabelImage image(width, static_cast<int>(values.size()) / width, 1);
  image.pixels = std::move(values);
  return image;
}

TEST(MaskMetrics, PerfectPredictionWithOtherIdsScoresOne) {
  const LabelImage gt = Labels({1, 1, 2, 2,  //
                                1, 1, 2, 0});
  const LabelImage pred = Labels({7, 7, 9, 9,  //
                                  7, 7, 9, 0});
  const MaskScores scores = ScoreMasks({pred, pred}, {gt, gt});
  EXPECT_DOUBLE_EQ(scores.miou_s, 1.0);
  EXPECT_DOUBLE_EQ(scores.miou_m, 1.0);
  EXPECT_EQ(scores.gt_objects, 2);
  EXPECT_EQ(scores.pred_objects, 2);
  EXPECT_EQ(scores.views, 2);
}

TEST(MaskMetrics, InconsistentIdsLowerOnlyTheMultiViewScore) {
  const LabelImage gt = Labels({1, 1, 2, 2,  //
                                1, 1, 2, 2});
  // View 2 swaps the predicted ids: each view alone is perfect, the sequence is not.
  const LabelImage pred_a = Labels({5, 5, 6, 6,  //
                                    5, 5, 6, 6});
  const LabelImage pred_b = Labels({6, 6, 5, 5,  //
                                    6, 6, 5, 5});
  const MaskScores scores = ScoreMasks({pred_a, pred_b}, {gt, gt});
  EXPECT_DOUBLE_EQ(scores.miou_s, 1.0);
  // Globally, id 5 covers gt 1 in view a (4 px) and gt 2 in view b: I = 4, U = 8 + 8 - 4 = 12.
  EXPECT_NEAR(scores.miou_m, 4.0 / 12.0, 1e-12);
}

TEST(MaskMetrics, PartialOverlapAndMissedObjects) {
  const LabelImage gt = Labels({1, 1, 1, 1,  //
                                2, 2, 3, 3});
  // Prediction 4 covers gt 1 and spills onto gt 2 (I = 4, U = 6); gt 2 and 3 get nothing else.
  const LabelImage pred = Labels({4, 4, 4, 4,  //
                                  4, 4, 0, 0});
  const MaskScores scores = ScoreMasks({pred}, {gt});
  EXPECT_NEAR(scores.per_view[0], (4.0 / 6.0) / 3.0, 1e-12);
  EXPECT_NEAR(scores.miou_m, (4.0 / 6.0) / 3.0, 1e-12);
}

TEST(MaskMetrics, AssignmentPrefersTheGlobalOptimum) {
  const LabelImage gt = Labels({1, 1, 1, 1,  //
                                1, 1, 2, 2});
  const LabelImage pred = Labels({8, 8, 8, 8,  //
                                  8, 7, 8, 7});
  // I(8,1)=5, |8|=6, |1|=6 -> 5/7; I(8,2)=1 -> 1/7; I(7,1)=1, |7|=2 -> 1/7; I(7,2)=1 -> 1/3.
  // Best: (1,8)+(2,7) = 5/7 + 1/3.
  const MaskScores scores = ScoreMasks({pred}, {gt});
  EXPECT_NEAR(scores.miou_s, (5.0 / 7.0 + 1.0 / 3.0) / 2.0, 1e-12);
}

TEST(MaskMetrics, ViewsWithoutGroundTruthAreSkipped) {
  const LabelImage empty_gt = Labels({0, 0, 0, 0});
  const LabelImage gt = Labels({1, 1, 0, 0});
  const LabelImage pred = Labels({3, 3, 0, 0});
  const MaskScores scores = ScoreMasks({pred, pred}, {empty_gt, gt});
  EXPECT_EQ(scores.views, 1);
  EXPECT_DOUBLE_EQ(scores.per_view[0], -1.0);
  EXPECT_DOUBLE_EQ(scores.miou_s, 1.0);
  // The prediction over unlabelled ground truth in view 0 still counts in its area: I = 2, U = 4.
  EXPECT_NEAR(scores.miou_m, 0.5, 1e-12);
}

TEST(MaskMetrics, RejectsMismatchedInput) {
  EXPECT_THROW(ScoreMasks({Labels({1, 1, 1, 1})}, {Labels({1, 1, 1, 1, 1, 1, 1, 1})}), ccgs::InputError);
  EXPECT_THROW(ScoreMasks({Labels({1, 1, 1, 1})}, {}), ccgs::InputError);
  LabelImage two_channel(2, 1, 2);
  LabelImage one_channel(2, 1, 1);
  EXPECT_THROW(ScoreMasks({two_channel}, {one_channel}), ccgs::InputError);
}

}  // namespace
}  // namespace ccgs::eval
