// 2D mask metrics of the association stage. mIoU_s scores each view alone (predicted masks matched
// to ground-truth masks per view by linear assignment); mIoU_m scores the sequence as a whole: one
// IoU matrix accumulated over all views for masks that share an id, one assignment, so ids that
// change between views are penalised.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::eval {

// A predicted id on one ground-truth object, over the whole sequence.
struct IdOnObject {
  sdk::label_t pred = sdk::kNoObject;
  std::int64_t pixels = 0;  // of the object's pixels that carry this id
  bool mostly_here = false;  // this object holds more of the id's pixels than any other object does
};

// One ground-truth id over the whole sequence.
struct ObjectScore {
  sdk::label_t gt = sdk::kNoObject;
  std::int64_t area = 0;               // its pixels over all views
  sdk::label_t pred = sdk::kNoObject;  // the prediction mIoU_m assigned to it (kNoObject: none)
  double iou = 0;                      // that prediction's IoU with it
  std::vector<IdOnObject> ids;         // predicted ids on its pixels, most pixels first
};

// The pieces an object is split into: predicted ids that lie mostly on it and hold at least
// `share` of its pixels (1 when one id covers it; a neighbour's id bleeding over its edge is no
// piece of it, an id it shares with a neighbour counts for the one holding more of it).
int Pieces(const ObjectScore& object, double share);
// The share a piece must hold: 5% of the object's pixels over the sequence, large enough that a
// few frames' boundary noise is no piece, small enough that a fragment one sees in the renders is.
constexpr double kPieceShare = 0.05;

struct MaskScores {
  double miou_s = 0;  // mean over views of the per-view mIoU, in [0, 1]
  double miou_m = 0;  // multi-view mIoU, in [0, 1]
  int views = 0;
  int gt_objects = 0;    // distinct ground-truth ids over the sequence
  int pred_objects = 0;  // distinct predicted ids over the sequence
  std::vector<double> per_view;  // mIoU of each view in the order added; -1 where it had no ground truth
  std::vector<ObjectScore> objects;  // per ground-truth id, in id order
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

// How the given ground-truth objects (a scene's walls, floor and ceiling) come out: each should be
// one id. Objects absent from the scores are left out.
struct SurfacePieces {
  int surfaces = 0;     // of the given objects, those the sequence shows
  int in_one_id = 0;    // of them, those in exactly one piece (Pieces(.., kPieceShare) == 1)
  int most_pieces = 0;  // the largest number of pieces of one of them
  std::vector<std::pair<sdk::label_t, int>> pieces;  // per object shown: its id and pieces
};
SurfacePieces CountSurfacePieces(const MaskScores& scores, const std::vector<sdk::label_t>& objects);

MaskScores ScoreMasks(const std::vector<sdk::LabelImage>& predicted,
                      const std::vector<sdk::LabelImage>& ground_truth);

}  // namespace ccgs::eval
