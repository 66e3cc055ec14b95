// 2D mask metrics of the association stage. mIoU_s scores each view alone (predicted masks matched
// to ground-truth masks per view by linear assignment); mIoU_m scores the sequence as a whole: one
// IoU matrix accumulated over all views for masks that share an id, one assignment, so ids that
// change between views are penalised.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::eval {

struct MaskScores {
  double miou_s = 0;  // mean over views of the per-view mIoU, in [0, 1]
  double miou_m = 0;  // multi-view mIoU, in [0, 1]
  int views = 0;
  int gt_objects = 0;    // distinct ground-truth ids over the sequence
  int pred_objects = 0;  // distinct predicted ids over the sequence
  std::vector<double> per_view;  // mIoU of each view in the order added; -1 where it had no ground truth
};

// Feeds views one at a time so a long sequence need not be held in memory. Label 0 is "no object"
// on both sides: it is never a mask, but predicted pixels over unlabelled ground truth still count
// in the predicted mask's area (and so lower its IoU).
//   per-view mIoU = mean over the view's ground-truth masks of the IoU of the prediction assigned
//                   to it (0 when none); a view without ground-truth masks is skipped.
//   mIoU_m        = mean over ground-truth ids of IoU(p, g) = sum_v |P_v ∩ G_v| / sum_v |P_v ∪ G_v|
//                   for the prediction id p assigned to g by one assignment over the whole sequence.
class MaskMetricAccumulator {
 public:
  // Throws ccgs::InputError when the images differ in size or are not single-channel.
  void AddView(const sdk::LabelImage& predicted, const sdk::LabelImage& ground_truth);
  MaskScores Finish() const;

 private:
  std::unordered_map<std::uint64_t, std::int64_t> intersection_;  // (pred, gt) -> pixels
  std::unordered_map<sdk::label_t, std::int64_t> pred_area_, gt_area_;
  std::vector<double> per_view_;
};

MaskScores ScoreMasks(const std::vector<sdk::LabelImage>& predicted,
                      const std::vector<sdk::LabelImage>& ground_truth);

}  // namespace ccgs::eval
