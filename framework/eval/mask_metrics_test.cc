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

TEST(MaskMetrics, PiecesCountIdsLyingMostlyOnAnObject) {
  // 20 pixels: gt 1 (a wall, 12 px) is split between ids 5 (8 px) and 6 (3 px), and id 7 of its
  // neighbour gt 2 (8 px) bleeds onto 1 pixel of it.
  const LabelImage gt = Labels({1, 1, 1, 1, 1, 1, 1, 1, 1, 1,  //
                                1, 1, 2, 2, 2, 2, 2, 2, 2, 2}, 10);
  const LabelImage pred = Labels({5, 5, 5, 5, 5, 5, 5, 5, 6, 6,  //
                                  6, 7, 7, 7, 7, 7, 7, 7, 7, 7}, 10);
  const MaskScores scores = ScoreMasks({pred}, {gt});
  ASSERT_EQ(scores.objects.size(), 2u);
  const ObjectScore& wall = scores.objects[0];
  EXPECT_EQ(wall.gt, 1);
  EXPECT_EQ(wall.area, 12);
  EXPECT_EQ(wall.pred, 5);
  EXPECT_NEAR(wall.iou, 8.0 / 12.0, 1e-12);
  ASSERT_EQ(wall.ids.size(), 3u);
  EXPECT_EQ(wall.ids[0].pred, 5);
  EXPECT_EQ(wall.ids[0].pixels, 8);
  EXPECT_TRUE(wall.ids[1].mostly_here);   // id 6: all 3 of its pixels
  EXPECT_FALSE(wall.ids[2].mostly_here);  // id 7: 1 of its 9 pixels
  EXPECT_EQ(Pieces(wall, kPieceShare), 2);
  EXPECT_EQ(Pieces(wall, 0.3), 1);  // id 6 holds 25% of it
  EXPECT_EQ(Pieces(scores.objects[1], kPieceShare), 1);
  const SurfacePieces surfaces = CountSurfacePieces(scores, {1, 2, 3});  // 3 is not in the sequence
  EXPECT_EQ(surfaces.surfaces, 2);
  EXPECT_EQ(surfaces.in_one_id, 1);
  EXPECT_EQ(surfaces.most_pieces, 2);
  EXPECT_EQ(surfaces.pieces, (std::vector<std::pair<sdk::label_t, int>>{{1, 2}, {2, 1}}));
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
