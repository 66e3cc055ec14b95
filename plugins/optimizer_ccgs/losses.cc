#include "plugins/optimizer_ccgs/losses.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/eval/field_metrics.h"
#include "plugins/optimizer_ccgs/losses_impl.h"

namespace ccgs::optim {

ImageLoss ImageLossAndGradient(const sdk::ImageView<float>& rendered, const sdk::ImageView<float>& target,
                               double lambda_dssim, std::vector<float>* grad) {
  CCGS_CHECK(rendered.width == target.width && rendered.height == target.height &&
                 rendered.channels == target.channels,
             "image loss: rendered " << rendered.width << "x" << rendered.height << " vs target " << target.width
                                     << "x" << target.height);
  const std::size_t n = static_cast<std::size_t>(rendered.width) * rendered.height * rendered.channels;
  ImageLoss loss;
  std::vector<float> ssim_grad;
  loss.ssim = lambda_dssim > 0 ? eval::Ssim(rendered, target, grad ? &ssim_grad : nullptr) : 1.0;
  double l1 = 0;
  const float l1_scale = static_cast<float>((1.0 - lambda_dssim) / static_cast<double>(n));
  if (grad) grad->assign(n, 0.f);
  for (std::size_t i = 0; i < n; ++i) {
    const float d = rendered.pixels[i] - target.pixels[i];
    l1 += std::abs(d);
    if (grad) {
      (*grad)[i] = (d > 0 ? l1_scale : d < 0 ? -l1_scale : 0.f);
      if (lambda_dssim > 0) (*grad)[i] -= static_cast<float>(lambda_dssim) * ssim_grad[i];
    }
  }
  loss.l1 = l1 / static_cast<double>(n);
  loss.total = (1.0 - lambda_dssim) * loss.l1 + lambda_dssim * (1.0 - loss.ssim);
  return loss;
}

double IdentityCrossEntropy(const float* features, std::int64_t count, const std::int32_t* targets,
                            const Classifier& classifier, double weight, float* v_features, float* v_weights,
                            float* v_bias, std::int64_t* counted) {
  const int dim = classifier.dim, classes = classifier.classes;
  CCGS_CHECK(classes >= 1 && classes <= kMaxClasses,
             "identity classifier: " << classes << " classes (1.." << kMaxClasses << " supported)");
  CCGS_CHECK(classifier.weights.size() == static_cast<std::size_t>(classes) * dim &&
                 classifier.bias.size() == static_cast<std::size_t>(classes),
             "identity classifier: weights/bias sizes do not match " << classes << " x " << dim);
  std::int64_t valid = 0;
  for (std::int64_t i = 0; i < count; ++i) valid += targets[i] >= 0 ? 1 : 0;
  if (counted) *counted = valid;
  if (v_features) std::fill(v_features, v_features + count * dim, 0.f);
  if (valid == 0) return 0.0;
  const float scale = static_cast<float>(weight / static_cast<double>(valid));
  const bool want_classifier = v_weights || v_bias;
  std::mutex merge;
  double total = 0;
  // Chunks accumulate classifier gradients privately and merge once.
  core::ParallelForRange(count, 2048, [&](std::int64_t begin, std::int64_t end) {
    std::vector<float> scratch(classes), vw, vb;
    if (want_classifier) {
      vw.assign(static_cast<std::size_t>(classes) * dim, 0.f);
      vb.assign(classes, 0.f);
    }
    double local = 0;
    for (std::int64_t i = begin; i < end; ++i) {
      const int t = targets[i];
      if (t < 0) continue;
      CCGS_CHECK(t < classes, "identity cross-entropy: target class " << t << " >= " << classes);
      local += ClassifierCrossEntropy(classifier.weights.data(), classifier.bias.data(), features + i * dim, dim,
                                      classes, t, scale, scratch.data(),
                                      v_features ? v_features + i * dim : nullptr,
                                      want_classifier ? vw.data() : nullptr, want_classifier ? vb.data() : nullptr);
    }
    std::lock_guard<std::mutex> lock(merge);
    total += local;
    if (v_weights) {
      for (std::size_t j = 0; j < vw.size(); ++j) v_weights[j] += vw[j];
    }
    if (v_bias) {
      for (int k = 0; k < classes; ++k) v_bias[k] += vb[k];
    }
  });
  return total / static_cast<double>(valid);
}

}  // namespace ccgs::optim
