#include "framework/eval/field_metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "framework/algorithms/linear_assignment.h"
#include "framework/algorithms/point_index.h"
#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/eval/mask_metrics.h"
#include "framework/render/field_render.h"
#include "framework/render/image_loss.h"
#include "framework/render/rasterizer.h"

namespace ccgs::eval {

namespace {

void CheckSameShape(const sdk::ImageView<float>& a, const sdk::ImageView<float>& b, const char* what) {
  CCGS_CHECK(a.width == b.width && a.height == b.height && a.channels == b.channels,
             what << ": images differ in shape (" << a.width << "x" << a.height << "x" << a.channels << " vs "
                  << b.width << "x" << b.height << "x" << b.channels << ")");
  CCGS_CHECK(a.width > 0 && a.height > 0 && a.channels > 0, what << ": empty image");
}

}  // namespace

double Psnr(const sdk::ImageView<float>& a, const sdk::ImageView<float>& b) {
  CheckSameShape(a, b, "PSNR");
  const std::size_t n = static_cast<std::size_t>(a.width) * a.height * a.channels;
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = static_cast<double>(a.pixels[i]) - b.pixels[i];
    sum += d * d;
  }
  const double mse = sum / static_cast<double>(n);
  if (mse <= 0) return std::numeric_limits<double>::infinity();
  return -10.0 * std::log10(mse);
}

sdk::Image<float> ToFloatImage(const sdk::ImageView<std::uint8_t>& image) {
  sdk::Image<float> out(image.width, image.height, image.channels);
  for (std::size_t i = 0; i < out.pixels.size(); ++i) out.pixels[i] = image.pixels[i] / 255.0f;
  return out;
}

double Ssim(const sdk::ImageView<float>& a, const sdk::ImageView<float>& b, std::vector<float>* grad_a) {
  CheckSameShape(a, b, "SSIM");
  // The image loss with lambda = 1 is 1 - SSIM: its sums give SSIM, its gradient is -dSSIM/da.
  const render::ImageLossInputs in = render::ImageLossInputsOf(a, b, "SSIM");
  // Scratch kept per thread: the optimiser's tests and the evaluation call this on one image size.
  thread_local render::ImageLossWorkspace workspace;
  render::ImageLossSums sums;
  if (grad_a) grad_a->resize(static_cast<std::size_t>(in.count()));
  render::ImageLoss(core::Device{}, in, 1.f, grad_a ? grad_a->data() : nullptr, &sums, &workspace);
  if (grad_a) {
    for (float& g : *grad_a) g = -g;
  }
  return sums.ssim / static_cast<double>(in.count());
}

Miou3dResult Miou3d(std::span<const float> gaussian_means, std::span<const sdk::label_t> gaussian_labels,
                    std::span<const float> gt_xyz, std::span<const sdk::label_t> gt_labels,
                    const Miou3dOptions& options) {
  CCGS_CHECK(gaussian_means.size() == gaussian_labels.size() * 3,
             "mIoU_3D: " << gaussian_means.size() / 3 << " Gaussian centres but " << gaussian_labels.size()
                         << " labels");
  CCGS_CHECK(gt_xyz.size() == gt_labels.size() * 3,
             "mIoU_3D: " << gt_xyz.size() / 3 << " ground-truth points but " << gt_labels.size() << " labels");
  CCGS_CHECK(options.gamma > 0, "mIoU_3D: gamma must be positive, got " << options.gamma);
  Miou3dResult result;
  const std::size_t n = gaussian_labels.size();
  // Ground-truth class per Gaussian (ignore_label = no category).
  std::vector<sdk::label_t> carried(n, options.ignore_label);
  std::vector<char> far(n, 0);
  if (!gt_labels.empty()) {
    algorithms::PointIndex index(gt_xyz);
    const float gamma2 = static_cast<float>(options.gamma * options.gamma);
    core::ParallelFor(static_cast<std::int64_t>(n), [&](std::int64_t i) {
      float d2 = 0;
      const std::int64_t j = index.Nearest(gaussian_means.data() + i * 3, &d2);
      if (j >= 0 && d2 <= gamma2) carried[i] = gt_labels[j];
      else far[i] = 1;
    }, 256);
  } else {
    std::fill(far.begin(), far.end(), 1);
  }
  for (char f : far) result.far_gaussians += f;

  std::vector<sdk::label_t> gt_classes;
  for (sdk::label_t l : gt_labels) {
    if (l != options.ignore_label) gt_classes.push_back(l);
  }
  std::sort(gt_classes.begin(), gt_classes.end());
  gt_classes.erase(std::unique(gt_classes.begin(), gt_classes.end()), gt_classes.end());
  if (gt_classes.empty()) return result;
  std::vector<sdk::label_t> pred_classes;
  for (sdk::label_t l : gaussian_labels) {
    if (l != sdk::kNoObject) pred_classes.push_back(l);
  }
  std::sort(pred_classes.begin(), pred_classes.end());
  pred_classes.erase(std::unique(pred_classes.begin(), pred_classes.end()), pred_classes.end());

  const std::size_t g = gt_classes.size(), p = pred_classes.size();
  auto gt_slot = [&](sdk::label_t l) -> std::int64_t {
    auto it = std::lower_bound(gt_classes.begin(), gt_classes.end(), l);
    return (it != gt_classes.end() && *it == l) ? it - gt_classes.begin() : -1;
  };
  auto pred_slot = [&](sdk::label_t l) -> std::int64_t {
    auto it = std::lower_bound(pred_classes.begin(), pred_classes.end(), l);
    return (it != pred_classes.end() && *it == l) ? it - pred_classes.begin() : -1;
  };
  std::vector<double> inter(g * p, 0), gt_count(g, 0), pred_count(p, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t gi = gt_slot(carried[i]);
    const std::int64_t pi = pred_slot(gaussian_labels[i]);
    if (gi >= 0) gt_count[gi] += 1;
    if (pi >= 0) pred_count[pi] += 1;
    if (gi >= 0 && pi >= 0) inter[gi * p + pi] += 1;
  }
  std::vector<double> iou(g * p, 0);
  for (std::size_t a = 0; a < g; ++a) {
    for (std::size_t b = 0; b < p; ++b) {
      const double u = gt_count[a] + pred_count[b] - inter[a * p + b];
      iou[a * p + b] = u > 0 ? inter[a * p + b] / u : 0;
    }
  }
  std::vector<int> match(g, algorithms::kUnassigned);
  if (p > 0) {
    std::vector<double> cost(iou.size());
    for (std::size_t i = 0; i < iou.size(); ++i) cost[i] = 1.0 - iou[i];
    match = algorithms::SolveAssignment(cost, static_cast<int>(g), static_cast<int>(p));
  }
  double total = 0;
  for (std::size_t a = 0; a < g; ++a) {
    const double v = match[a] >= 0 ? iou[a * p + match[a]] : 0;
    result.class_iou[gt_classes[a]] = v;
    if (match[a] >= 0) result.matched[gt_classes[a]] = pred_classes[match[a]];
    total += v;
  }
  result.miou = total / static_cast<double>(g);
  return result;
}

ChamferResult Chamfer(std::span<const float> gaussian_means, std::span<const float> gt_xyz) {
  CCGS_CHECK(!gaussian_means.empty() && !gt_xyz.empty(), "Chamfer: both point sets must be non-empty ("
                                                              << gaussian_means.size() / 3 << " centres, "
                                                              << gt_xyz.size() / 3 << " ground-truth points)");
  ChamferResult result;
  const algorithms::PointIndex gt_index(gt_xyz);
  const algorithms::PointIndex field_index(gaussian_means);
  auto mean = [](const std::vector<float>& v) {
    double s = 0;
    for (float x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  result.field_to_gt = mean(algorithms::NearestDistances(gt_index, gaussian_means));
  result.gt_to_field = mean(algorithms::NearestDistances(field_index, gt_xyz));
  result.chamfer = 0.5 * (result.field_to_gt + result.gt_to_field);
  return result;
}

FieldScores EvaluateField(const sdk::GaussianField& field, std::span<const sdk::Frame> frames,
                          std::span<const sdk::MaskSet> gt_masks, const sdk::SegmentedPointCloud* gt_cloud,
                          const FieldEvaluationOptions& options, std::vector<sdk::Image<float>>* renders,
                          std::vector<sdk::LabelImage>* segmentations) {
  CCGS_CHECK_INPUT(gt_masks.empty() || gt_masks.size() == frames.size(),
                   "field evaluation: " << gt_masks.size() << " ground-truth mask sets for " << frames.size()
                                        << " frames");
  FieldScores scores;
  scores.gaussians = static_cast<std::int64_t>(field.size());
  scores.views = static_cast<int>(frames.size());
  scores.has_masks = !gt_masks.empty();
  MaskMetricAccumulator masks;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const sdk::Frame& frame = frames[i];
    sdk::Image<float> rgb;
    sdk::LabelImage labels;
    render::RenderField(field, frame.camera, &rgb, scores.has_masks || segmentations ? &labels : nullptr,
                        options.alpha_threshold, options.background);
    const sdk::Image<float> truth = ToFloatImage(frame.rgb);
    const double psnr = Psnr(rgb, truth);
    scores.per_view_psnr.push_back(psnr);
    scores.psnr += psnr / frames.size();
    scores.ssim += Ssim(rgb, truth) / frames.size();
    if (scores.has_masks) masks.AddView(labels, gt_masks[i].labels);
    if (renders) renders->push_back(std::move(rgb));
    if (segmentations) segmentations->push_back(std::move(labels));
  }
  if (scores.has_masks) {
    const MaskScores m = masks.Finish();
    scores.miou_s = m.miou_s;
    scores.miou_m = m.miou_m;
  }
  if (gt_cloud && gt_cloud->size() > 0 && field.size() > 0) {
    scores.has_cloud = true;
    std::vector<float> aligned;
    if (options.align_3d) {
      aligned = field.means;
      options.align_3d->ApplyInPlace(aligned);
    }
    const std::vector<float>& means = options.align_3d ? aligned : field.means;
    const Miou3dResult m = Miou3d(means, field.labels, gt_cloud->xyz, gt_cloud->labels, options.miou3d);
    scores.miou_3d = m.miou;
    scores.far_gaussians = m.far_gaussians;
    scores.chamfer = Chamfer(means, gt_cloud->xyz);
  }
  return scores;
}

}  // namespace ccgs::eval
