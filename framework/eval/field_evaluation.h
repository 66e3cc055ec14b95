// Scoring a field against a dataset's held-out frames and ground truth, for `ccgs eval field`,
// `ccgs ablate` and the benchmark: the frames of the test split (all frames when the dataset holds
// none out), the instance masks and the labelled point cloud when the dataset has them.
#pragma once

#include <filesystem>
#include <vector>

#include "ccgs/sdk/status.h"
#include "framework/eval/field_metrics.h"
#include "framework/io/dataset.h"

namespace ccgs::eval {

struct DatasetFieldEvaluation {
  FieldScores scores;
  std::vector<sdk::Frame> frames;             // the frames scored
  std::vector<sdk::Image<float>> renders;     // when asked for
  std::vector<sdk::LabelImage> segmentations; // when asked for
};

DatasetFieldEvaluation EvaluateFieldOnDataset(const sdk::GaussianField& field, const io::Dataset& dataset,
                                              const FieldEvaluationOptions& options = {}, bool keep_renders = false);

// The similarity taking the reconstruction's frame onto the ground truth's, from camera centres:
// every frame of `reconstruction` (any layout; the poses a run trained with, e.g. a COLMAP or
// DUSt3R export) whose name is also a frame of `ground_truth` pairs its centre with that frame's.
// Throws ccgs::InputError naming both folders when fewer than 3 frames match or their centres are
// collinear.
SimilarityFit AlignByCameraCentres(const io::Dataset& reconstruction, const io::Dataset& ground_truth);

// Writes each scored view's render and segmentation as <frame>_rgb.png and <frame>_segmentation.png
// into `dir` (created; atomic writes). Needs an evaluation made with keep_renders.
void WriteEvaluationRenders(const DatasetFieldEvaluation& evaluation, const std::filesystem::path& dir);

// The ids of the objects whose class name is "wall", "floor" or "ceiling" (case-insensitive, the
// whole name: "wall-plug" is no wall), the room's structure in the generator's and Replica's classes.
std::vector<sdk::label_t> StructureObjects(const std::vector<io::ObjectInfo>& objects);

// The scores as named figures (PSNR in dB, SSIM in [0, 1], mIoUs in percent, Chamfer in scene units).
sdk::Figures FieldScoreFigures(const FieldScores& scores);

}  // namespace ccgs::eval
