#include "framework/eval/mask_metrics.h"

#include <algorithm>
#include <map>

#include "framework/core/check.h"
#include "framework/algorithms/linear_assignment.h"

namespace ccgs::eval {
namespace {

std::uint64_t PairKey(sdk::label_t pred, sdk::label_t gt) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(pred)) << 32) |
         static_cast<std::uint32_t>(gt);
}

// Mean over ground-truth ids of the IoU of the assigned prediction; `objects` (optional) gets, per
// ground-truth id in id order, its assigned prediction and IoU.
double AssignedMeanIou(const std::unordered_map<std::uint64_t, std::int64_t>& intersection,
                       const std::unordered_map<sdk::label_t, std::int64_t>& pred_area,
                       const std::unordered_map<sdk::label_t, std::int64_t>& gt_area,
                       std::vector<ObjectScore>* objects = nullptr) {
  if (gt_area.empty()) return 0.0;
  std::map<sdk::label_t, int> gt_index, pred_index;
  for (const auto& [id, area] : gt_area) gt_index.emplace(id, 0);
  int k = 0;
  for (auto& [id, index] : gt_index) index = k++;
  // Only predictions that overlap some ground truth can be assigned with IoU > 0.
  for (const auto& [key, count] : intersection) {
    pred_index.emplace(static_cast<sdk::label_t>(key >> 32), 0);
  }
  std::vector<sdk::label_t> pred_of_column;
  for (auto& [id, index] : pred_index) {
    index = static_cast<int>(pred_of_column.size());
    pred_of_column.push_back(id);
  }
  const int rows = static_cast<int>(gt_index.size());
  const int cols = static_cast<int>(pred_index.size());
  if (objects) {
    objects->clear();
    for (const auto& [id, index] : gt_index) objects->push_back({id, gt_area.at(id)});
  }
  if (cols == 0) return 0.0;
  std::vector<double> iou(static_cast<std::size_t>(rows) * cols, 0.0);
  for (const auto& [key, count] : intersection) {
    const auto pred = static_cast<sdk::label_t>(key >> 32);
    const auto gt = static_cast<sdk::label_t>(key & 0xffffffffu);
    const double uni = static_cast<double>(pred_area.at(pred) + gt_area.at(gt) - count);
    iou[static_cast<std::size_t>(gt_index[gt]) * cols + pred_index[pred]] = count / uni;
  }
  std::vector<double> cost(iou.size());
  std::transform(iou.begin(), iou.end(), cost.begin(), [](double v) { return 1.0 - v; });
  const std::vector<int> match = algorithms::SolveAssignment(cost, rows, cols);
  double sum = 0;
  for (int r = 0; r < rows; ++r) {
    if (match[r] == algorithms::kUnassigned) continue;
    const double value = iou[static_cast<std::size_t>(r) * cols + match[r]];
    sum += value;
    if (objects && value > 0) (*objects)[r].pred = pred_of_column[match[r]], (*objects)[r].iou = value;
  }
  if (objects) {
    // Each prediction's largest ground-truth overlap, to tell the object it mostly lies on.
    std::unordered_map<sdk::label_t, std::int64_t> largest;
    for (const auto& [key, count] : intersection) {
      std::int64_t& l = largest[static_cast<sdk::label_t>(key >> 32)];
      l = std::max(l, count);
    }
    for (const auto& [key, count] : intersection) {
      const auto pred = static_cast<sdk::label_t>(key >> 32);
      (*objects)[gt_index[static_cast<sdk::label_t>(key & 0xffffffffu)]].ids.push_back({pred, count, count == largest[pred]});
    }
    for (ObjectScore& o : *objects) {
      std::sort(o.ids.begin(), o.ids.end(), [](const IdOnObject& a, const IdOnObject& b) {
        return a.pixels != b.pixels ? a.pixels > b.pixels : a.pred < b.pred;
      });
    }
  }
  return sum / rows;
}

}  // namespace

void MaskMetricAccumulator::AddView(const sdk::LabelImage& predicted, const sdk::LabelImage& ground_truth) {
  const std::size_t view = per_view_.size();
  CCGS_CHECK_INPUT(predicted.channels == 1 && ground_truth.channels == 1,
                   "view " << view << ": label images must have one channel (predicted has "
                           << predicted.channels << ", ground truth " << ground_truth.channels << ")");
  CCGS_CHECK_INPUT(predicted.width == ground_truth.width && predicted.height == ground_truth.height,
                   "view " << view << ": predicted masks are " << predicted.width << "x" << predicted.height
                           << " but ground truth is " << ground_truth.width << "x" << ground_truth.height);
  CCGS_CHECK_INPUT(predicted.pixels.size() == predicted.pixel_count() &&
                       ground_truth.pixels.size() == ground_truth.pixel_count(),
                   "view " << view << ": label image buffer does not match its size");
  std::unordered_map<std::uint64_t, std::int64_t> inter;
  std::unordered_map<sdk::label_t, std::int64_t> pa, ga;
  const std::size_t n = predicted.pixel_count();
  // Runs of equal pairs are common in label images: count them before touching the maps.
  std::size_t i = 0;
  while (i < n) {
    const sdk::label_t p = predicted.pixels[i], g = ground_truth.pixels[i];
    std::size_t j = i + 1;
    while (j < n && predicted.pixels[j] == p && ground_truth.pixels[j] == g) ++j;
    const auto run = static_cast<std::int64_t>(j - i);
    if (p != sdk::kNoObject) pa[p] += run;
    if (g != sdk::kNoObject) ga[g] += run;
    if (p != sdk::kNoObject && g != sdk::kNoObject) inter[PairKey(p, g)] += run;
    i = j;
  }
  if (!ga.empty()) per_view_.push_back(AssignedMeanIou(inter, pa, ga));
  else per_view_.push_back(-1.0);  // no ground truth in this view: skipped in the mean
  for (const auto& [key, count] : inter) intersection_[key] += count;
  for (const auto& [id, area] : pa) pred_area_[id] += area;
  for (const auto& [id, area] : ga) gt_area_[id] += area;
}

MaskScores MaskMetricAccumulator::Finish() const {
  MaskScores scores;
  double sum = 0;
  int counted = 0;
  for (double v : per_view_) {
    if (v < 0) continue;
    sum += v;
    ++counted;
  }
  scores.views = counted;
  scores.miou_s = counted ? sum / counted : 0.0;
  scores.per_view = per_view_;
  scores.miou_m = AssignedMeanIou(intersection_, pred_area_, gt_area_, &scores.objects);
  scores.gt_objects = static_cast<int>(gt_area_.size());
  scores.pred_objects = static_cast<int>(pred_area_.size());
  return scores;
}

int Pieces(const ObjectScore& object, double share) {
  int count = 0;
  for (const IdOnObject& id : object.ids) count += id.mostly_here && id.pixels >= share * object.area;
  return count;
}

SurfacePieces CountSurfacePieces(const MaskScores& scores, const std::vector<sdk::label_t>& objects) {
  SurfacePieces out;
  for (const ObjectScore& o : scores.objects) {
    if (std::find(objects.begin(), objects.end(), o.gt) == objects.end()) continue;
    const int pieces = Pieces(o, kPieceShare);
    ++out.surfaces;
    out.in_one_id += pieces == 1;
    out.most_pieces = std::max(out.most_pieces, pieces);
    out.pieces.push_back({o.gt, pieces});
  }
  return out;
}

MaskScores ScoreMasks(const std::vector<sdk::LabelImage>& predicted,
                      const std::vector<sdk::LabelImage>& ground_truth) {
  CCGS_CHECK_INPUT(predicted.size() == ground_truth.size(),
                   predicted.size() << " predicted views but " << ground_truth.size() << " ground-truth views");
  MaskMetricAccumulator accumulator;
  for (std::size_t v = 0; v < predicted.size(); ++v) accumulator.AddView(predicted[v], ground_truth[v]);
  return accumulator.Finish();
}

}  // namespace ccgs::eval
