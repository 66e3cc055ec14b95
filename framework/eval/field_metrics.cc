#include "framework/eval/field_metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/eval/mask_metrics.h"
#include "framework/render/rasterizer.h"
#include "framework/eval/point_index.h"
#include "framework/eval/linear_assignment.h"

namespace ccgs::eval {

namespace {

constexpr int kSsimRadius = 5;  // 11x11 window
constexpr double kSsimSigma = 1.5;
constexpr float kC1 = 0.01f * 0.01f;
constexpr float kC2 = 0.03f * 0.03f;

std::array<float, 2 * kSsimRadius + 1> SsimWindow() {
  std::array<float, 2 * kSsimRadius + 1> w{};
  double sum = 0;
  for (int i = -kSsimRadius; i <= kSsimRadius; ++i) sum += std::exp(-(i * i) / (2 * kSsimSigma * kSsimSigma));
  for (int i = -kSsimRadius; i <= kSsimRadius; ++i) {
    w[i + kSsimRadius] = static_cast<float>(std::exp(-(i * i) / (2 * kSsimSigma * kSsimSigma)) / sum);
  }
  return w;
}

// Separable Gaussian blur of `count` planes of size w x h (plane-major) with zero padding. The window
// is symmetric, so this filter is its own adjoint (what the SSIM gradient relies on).
void Blur(const std::vector<float>& in, int w, int h, int count, std::vector<float>* out) {
  static const auto window = SsimWindow();
  // Scratch kept per thread: the optimiser calls this every iteration on the same image size, and
  // fresh large buffers would be page-faulted in each time.
  thread_local std::vector<float> scratch;
  scratch.resize(in.size());
  float* const tmp = scratch.data();  // the workers must see this thread's buffer
  out->resize(in.size());
  const std::size_t plane = static_cast<std::size_t>(w) * h;
  core::ParallelFor(static_cast<std::int64_t>(count) * h, [&](std::int64_t row) {
    const float* src = in.data() + (row / h) * plane + (row % h) * w;
    float* dst = tmp + (row / h) * plane + (row % h) * w;
    for (int x = 0; x < w; ++x) {
      float acc = 0;
      const int lo = std::max(-kSsimRadius, -x), hi = std::min(kSsimRadius, w - 1 - x);
      for (int k = lo; k <= hi; ++k) acc += window[k + kSsimRadius] * src[x + k];
      dst[x] = acc;
    }
  }, 8);
  core::ParallelFor(static_cast<std::int64_t>(count) * h, [&](std::int64_t row) {
    const std::size_t base = (row / h) * plane;
    const int y = static_cast<int>(row % h);
    float* dst = out->data() + base + static_cast<std::size_t>(y) * w;
    std::fill(dst, dst + w, 0.f);
    const int lo = std::max(-kSsimRadius, -y), hi = std::min(kSsimRadius, h - 1 - y);
    for (int k = lo; k <= hi; ++k) {
      const float wk = window[k + kSsimRadius];
      const float* src = tmp + base + static_cast<std::size_t>(y + k) * w;
      for (int x = 0; x < w; ++x) dst[x] += wk * src[x];
    }
  }, 8);
}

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
  const int w = a.width, h = a.height, c = a.channels;
  const std::size_t plane = static_cast<std::size_t>(w) * h;
  const std::size_t n = plane * c;
  // Planes: x, y, x*x, y*y, x*y for every channel, plane-major.
  thread_local std::vector<float> maps, blurred, partials, back;
  maps.resize(5 * n);
  for (std::size_t p = 0; p < plane; ++p) {
    for (int ch = 0; ch < c; ++ch) {
      const float x = a.pixels[p * c + ch], y = b.pixels[p * c + ch];
      const std::size_t o = ch * plane + p;
      maps[o] = x;
      maps[n + o] = y;
      maps[2 * n + o] = x * x;
      maps[3 * n + o] = y * y;
      maps[4 * n + o] = x * y;
    }
  }
  Blur(maps, w, h, 5 * c, &blurred);
  const float* mx = blurred.data();
  const float* my = mx + n;
  const float* exx = my + n;
  const float* eyy = exx + n;
  const float* exy = eyy + n;
  // d mean / d(mx, exx, exy) per pixel, blurred afterwards.
  if (grad_a) partials.resize(3 * n);
  const double inv_n = 1.0 / static_cast<double>(n);
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float a1 = 2 * mx[i] * my[i] + kC1;
    const float a2 = 2 * (exy[i] - mx[i] * my[i]) + kC2;
    const float b1 = mx[i] * mx[i] + my[i] * my[i] + kC1;
    const float b2 = exx[i] - mx[i] * mx[i] + eyy[i] - my[i] * my[i] + kC2;
    const float s = a1 * a2 / (b1 * b2);
    sum += s;
    if (grad_a) {
      const float inv = 1.0f / (b1 * b2);
      partials[i] = static_cast<float>(inv_n * (2 * my[i] * (a2 - a1) * inv - s * 2 * mx[i] * (b2 - b1) * inv));
      partials[n + i] = static_cast<float>(inv_n * (-s / b2));
      partials[2 * n + i] = static_cast<float>(inv_n * (2 * a1 * inv));
    }
  }
  if (grad_a) {
    Blur(partials, w, h, 3 * c, &back);
    grad_a->resize(n);
    for (std::size_t p = 0; p < plane; ++p) {
      for (int ch = 0; ch < c; ++ch) {
        const std::size_t o = ch * plane + p;
        const float x = a.pixels[p * c + ch], y = b.pixels[p * c + ch];
        (*grad_a)[p * c + ch] = back[o] + 2 * x * back[n + o] + y * back[2 * n + o];
      }
    }
  }
  return sum * inv_n;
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
    PointIndex index(gt_xyz);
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
  std::vector<int> match(g, kUnassigned);
  if (p > 0) {
    std::vector<double> cost(iou.size());
    for (std::size_t i = 0; i < iou.size(); ++i) cost[i] = 1.0 - iou[i];
    match = SolveAssignment(cost, static_cast<int>(g), static_cast<int>(p));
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
  const PointIndex gt_index(gt_xyz);
  const PointIndex field_index(gaussian_means);
  auto mean = [](const std::vector<float>& v) {
    double s = 0;
    for (float x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  result.field_to_gt = mean(NearestDistances(gt_index, gaussian_means));
  result.gt_to_field = mean(NearestDistances(field_index, gt_xyz));
  result.chamfer = 0.5 * (result.field_to_gt + result.gt_to_field);
  return result;
}

void RenderField(const sdk::GaussianField& field, const sdk::Camera& camera, sdk::Image<float>* rgb,
                 sdk::LabelImage* labels, float alpha_threshold) {
  const int w = camera.width, h = camera.height;
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  const int k = static_cast<int>(field.class_labels.size());
  const int d = field.identity_dim;
  const bool segment = labels && k > 0 && !field.identity.empty() &&
                       field.classifier_weights.size() == static_cast<std::size_t>(k) * d &&
                       field.classifier_bias.size() == static_cast<std::size_t>(k);
  std::vector<float> color(pixels * 3), features(segment ? pixels * d : 0), alpha(pixels);
  render::RenderOutputs outputs;
  outputs.color = color.data();
  outputs.features = segment ? features.data() : nullptr;
  outputs.alpha = alpha.data();
  render::ForwardState state;
  render::Forward(core::Device{}, render::RenderCamera::FromSdk(camera), render::ViewOf(field), render::RenderOptions{},
                  outputs, &state);
  if (rgb) {
    *rgb = sdk::Image<float>(w, h, 3);
    for (std::size_t i = 0; i < color.size(); ++i) rgb->pixels[i] = std::clamp(color[i], 0.f, 1.f);
  }
  if (labels) {
    *labels = sdk::LabelImage(w, h, 1, sdk::kNoObject);
    if (!segment) return;
    core::ParallelFor(static_cast<std::int64_t>(pixels), [&](std::int64_t p) {
      if (alpha[p] < alpha_threshold) return;
      const float* s = features.data() + p * d;
      int best = 0;
      float best_logit = -INFINITY;
      for (int c = 0; c < k; ++c) {
        float logit = field.classifier_bias[c];
        for (int j = 0; j < d; ++j) logit += field.classifier_weights[c * d + j] * s[j];
        if (logit > best_logit) {
          best_logit = logit;
          best = c;
        }
      }
      labels->pixels[p] = field.class_labels[best];
    }, 1024);
  }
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
    RenderField(field, frame.camera, &rgb, scores.has_masks || segmentations ? &labels : nullptr,
                options.alpha_threshold);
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
    const Miou3dResult m = Miou3d(field.means, field.labels, gt_cloud->xyz, gt_cloud->labels, options.miou3d);
    scores.miou_3d = m.miou;
    scores.far_gaussians = m.far_gaussians;
    scores.chamfer = Chamfer(field.means, gt_cloud->xyz);
  }
  return scores;
}

}  // namespace ccgs::eval
