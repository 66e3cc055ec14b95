#include "plugins/optimizer_ccgs/losses.h"

#include <algorithm>

#include "framework/core/check.h"
#include "framework/render/image_loss.h"
#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {

ImageLoss ImageLossAndGradient(const sdk::ImageView<float>& rendered, const sdk::ImageView<float>& target,
                               double lambda_dssim, std::vector<float>* grad) {
  const render::ImageLossInputs in = render::ImageLossInputsOf(rendered, target, "image loss");
  if (grad) grad->resize(static_cast<std::size_t>(in.count()));
  render::ImageLossWorkspace workspace;
  render::ImageLossSums sums;
  render::ImageLoss(core::Device{}, in, static_cast<float>(lambda_dssim), grad ? grad->data() : nullptr, &sums,
                    &workspace);
  ImageLoss loss;
  loss.l1 = sums.abs_difference / static_cast<double>(in.count());
  loss.ssim = lambda_dssim > 0 ? sums.ssim / static_cast<double>(in.count()) : 1.0;
  loss.total = (1.0 - lambda_dssim) * loss.l1 + lambda_dssim * (1.0 - loss.ssim);
  return loss;
}

ClassifierBuffers Classifier::Buffers(float* v_weights, float* v_bias) const {
  CCGS_CHECK(weights.size() == static_cast<std::size_t>(classes) * dim && bias.size() == static_cast<std::size_t>(classes),
             "identity classifier: weights/bias sizes do not match " << classes << " x " << dim);
  return {dim, classes, weights.data(), bias.data(), v_weights, v_bias};
}

double IdentityCrossEntropy(const float* features, std::int64_t count, const std::int32_t* targets,
                            const Classifier& classifier, double weight, float* v_features, float* v_weights,
                            float* v_bias, std::int64_t* counted) {
  const std::int64_t valid = std::count_if(targets, targets + count, [](std::int32_t t) { return t >= 0; });
  if (counted) *counted = valid;
  if (valid == 0) {
    if (v_features) std::fill(v_features, v_features + count * classifier.dim, 0.f);
    return 0.0;
  }
  double sum = 0;
  IdentityLossWorkspace workspace;
  IdentityLoss(core::Device{}, features, count, targets, classifier.Buffers(v_weights, v_bias),
               static_cast<float>(weight / static_cast<double>(valid)), v_features, &sum, &workspace);
  return sum / static_cast<double>(valid);
}

}  // namespace ccgs::optim
