#include "framework/eval/field_evaluation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <string>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/io/image_io.h"

namespace ccgs::eval {

DatasetFieldEvaluation EvaluateFieldOnDataset(const sdk::GaussianField& field, const io::Dataset& dataset,
                                              const FieldEvaluationOptions& options, bool keep_renders) {
  DatasetFieldEvaluation out;
  const io::Split split = dataset.FrameIndices(io::Split::kTest).empty() ? io::Split::kAll : io::Split::kTest;
  const std::vector<int> indices = dataset.FrameIndices(split);
  out.frames = dataset.LoadFrames(split);
  std::vector<sdk::MaskSet> masks;
  if (dataset.HasInstanceMasks()) {
    for (int i : indices) masks.push_back(dataset.LoadInstanceMasks(i));
  }
  sdk::SegmentedPointCloud cloud;
  if (dataset.HasPointCloud()) cloud = dataset.LoadPointCloud();
  out.scores = EvaluateField(field, out.frames, masks, dataset.HasPointCloud() ? &cloud : nullptr, options,
                             keep_renders ? &out.renders : nullptr, keep_renders ? &out.segmentations : nullptr);
  return out;
}

SimilarityFit AlignByCameraCentres(const io::Dataset& reconstruction, const io::Dataset& ground_truth) {
  std::map<std::string, int> gt_frame;
  for (int i = 0; i < ground_truth.size(); ++i) gt_frame.emplace(ground_truth.FilesAt(i).name, i);
  std::vector<double> source, target;
  for (int i = 0; i < reconstruction.size(); ++i) {
    const auto it = gt_frame.find(reconstruction.FilesAt(i).name);
    if (it == gt_frame.end()) continue;
    const auto& a = reconstruction.CameraAt(i).cam_to_world;
    const auto& b = ground_truth.CameraAt(it->second).cam_to_world;
    source.insert(source.end(), {a[3], a[7], a[11]});
    target.insert(target.end(), {b[3], b[7], b[11]});
  }
  CCGS_CHECK_INPUT(source.size() >= 9, "--align " << reconstruction.path() << ": only " << source.size() / 3
                                                  << " of its " << reconstruction.size()
                                                  << " frames have a frame of the same name in "
                                                  << ground_truth.path() << " (at least 3 are needed)");
  try {
    return FitSimilarity(source, target);
  } catch (const InputError& e) {
    throw InputError("--align " + reconstruction.path() + " against " + ground_truth.path() + ": " + e.what());
  }
}

std::vector<sdk::label_t> StructureObjects(const std::vector<io::ObjectInfo>& objects) {
  std::vector<sdk::label_t> out;
  for (const io::ObjectInfo& o : objects) {
    std::string name = o.class_name;
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    if (name == "wall" || name == "floor" || name == "ceiling") out.push_back(o.id);
  }
  return out;
}

sdk::Figures FieldScoreFigures(const FieldScores& s) {
  sdk::Figures f = {{"views", static_cast<double>(s.views)},
                    {"psnr", s.psnr},
                    {"ssim", s.ssim},
                    {"gaussians", static_cast<double>(s.gaussians)}};
  if (s.has_masks) {
    f.push_back({"miou_s", 100 * s.miou_s});
    f.push_back({"miou_m", 100 * s.miou_m});
  }
  if (s.has_cloud) {
    f.push_back({"miou_3d", 100 * s.miou_3d});
    f.push_back({"chamfer", s.chamfer.chamfer});
    f.push_back({"chamfer_field_to_gt", s.chamfer.field_to_gt});
    f.push_back({"chamfer_gt_to_field", s.chamfer.gt_to_field});
    f.push_back({"far_gaussians", static_cast<double>(s.far_gaussians)});
  }
  return f;
}

void WriteEvaluationRenders(const DatasetFieldEvaluation& evaluation, const std::filesystem::path& dir) {
  CCGS_CHECK(evaluation.renders.size() == evaluation.frames.size(),
             "WriteEvaluationRenders: the evaluation was made without keep_renders");
  core::EnsureWritableDirectory(dir);
  for (std::size_t i = 0; i < evaluation.frames.size(); ++i) {
    const auto& render = evaluation.renders[i];
    sdk::ImageRgb8 rgb(render.width, render.height, 3);
    for (std::size_t p = 0; p < rgb.pixels.size(); ++p) {
      rgb.pixels[p] = static_cast<std::uint8_t>(std::lround(std::clamp(render.pixels[p], 0.0f, 1.0f) * 255.f));
    }
    const std::string& name = evaluation.frames[i].name;
    io::WriteImagePng(dir / (name + "_rgb.png"), rgb);
    io::WriteImagePng(dir / (name + "_segmentation.png"), io::ColourizeLabels(evaluation.segmentations[i]));
  }
}

}  // namespace ccgs::eval
