// Metrics of a Gaussian segmentation field: image quality of re-rendered views (PSNR, SSIM, with the
// SSIM gradient the optimiser's D-SSIM loss uses), 3D segmentation quality against a labelled
// ground-truth point cloud (mIoU_3D as the CCGS paper defines it) and geometric accuracy (Chamfer).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/eval/alignment.h"

namespace ccgs::eval {

// PSNR in dB of `a` against `b` (same size and channels, values in [0, 1]). Identical images give
// +infinity.
double Psnr(const sdk::ImageView<float>& a, const sdk::ImageView<float>& b);

// Converts 8-bit pixels to [0, 1] floats (same layout).
sdk::Image<float> ToFloatImage(const sdk::ImageView<std::uint8_t>& image);

// Mean SSIM of `a` against `b` (same size and channels), 11x11 Gaussian window with sigma 1.5, zero
// padding, C1 = 0.01^2, C2 = 0.03^2, averaged over pixels and channels (as 3DGS computes it). When
// `grad_a` is given it receives d(mean SSIM)/d(a) in a's layout.
double Ssim(const sdk::ImageView<float>& a, const sdk::ImageView<float>& b, std::vector<float>* grad_a = nullptr);

struct Miou3dOptions {
  // Gaussians farther than gamma (scene units) from every ground-truth point get "no category", so
  // floaters count as false positives. The paper's 0.5 is for its normalised scenes.
  double gamma = 0.5;
  // Ground-truth label that means "no object" (ignored as a class).
  sdk::label_t ignore_label = sdk::kNoObject;
};

struct Miou3dResult {
  double miou = 0;                          // mean over ground-truth classes, in [0, 1]
  std::map<sdk::label_t, double> class_iou; // per ground-truth class
  std::map<sdk::label_t, sdk::label_t> matched;  // ground-truth class -> predicted label (one-to-one)
  std::int64_t far_gaussians = 0;           // Gaussians beyond gamma
};

// mIoU_3D: ground-truth labels are carried onto the Gaussian centres by nearest neighbour (beyond
// gamma: no category); predicted labels are matched one-to-one to ground-truth classes by maximum
// total IoU (linear assignment); each ground-truth class's IoU is over Gaussians. Both clouds must
// be in the same frame.
Miou3dResult Miou3d(std::span<const float> gaussian_means, std::span<const sdk::label_t> gaussian_labels,
                    std::span<const float> gt_xyz, std::span<const sdk::label_t> gt_labels,
                    const Miou3dOptions& options = {});

struct ChamferResult {
  double field_to_gt = 0;  // mean distance from a Gaussian centre to its nearest ground-truth point
  double gt_to_field = 0;  // mean distance from a ground-truth point to its nearest Gaussian centre
  double chamfer = 0;      // (field_to_gt + gt_to_field) / 2, scene units
};

// Symmetric Chamfer distance (unsquared, mean of the two directions).
ChamferResult Chamfer(std::span<const float> gaussian_means, std::span<const float> gt_xyz);

struct FieldEvaluationOptions {
  Miou3dOptions miou3d;
  // Applied to the Gaussian centres before mIoU_3D and Chamfer (the field's frame -> the ground
  // truth's); the rendered views use the frames' cameras as they are.
  std::optional<Similarity> align_3d;
  float alpha_threshold = 0.5f;  // for the rendered segmentation
  // The colour behind the field in the rendered views, each channel in [0, 1]: the one it was trained
  // over (black for ccgs unless the optimiser's `background` says otherwise).
  std::array<float, 3> background = {0, 0, 0};
};

struct FieldScores {
  int views = 0;
  double psnr = 0;     // mean over held-out views, dB
  double ssim = 0;     // mean over held-out views
  bool has_masks = false;
  double miou_s = 0;   // rendered segmentation vs ground-truth masks, [0, 1]
  double miou_m = 0;
  bool has_cloud = false;
  double miou_3d = 0;  // [0, 1]
  std::int64_t far_gaussians = 0;
  ChamferResult chamfer;
  std::int64_t gaussians = 0;
  std::vector<double> per_view_psnr;
};

// Scores a field on held-out frames: PSNR/SSIM of re-rendered views; mIoU_s/mIoU_m of the rendered
// segmentation against `gt_masks` (one per frame, or empty); mIoU_3D and Chamfer against `gt_cloud`
// (or null). Renders are returned when `renders` / `segmentations` are given.
FieldScores EvaluateField(const sdk::GaussianField& field, std::span<const sdk::Frame> frames,
                          std::span<const sdk::MaskSet> gt_masks, const sdk::SegmentedPointCloud* gt_cloud,
                          const FieldEvaluationOptions& options = {},
                          std::vector<sdk::Image<float>>* renders = nullptr,
                          std::vector<sdk::LabelImage>* segmentations = nullptr);

}  // namespace ccgs::eval
