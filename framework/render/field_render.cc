#include "framework/render/field_render.h"

#include <algorithm>
#include <cmath>

#include "framework/core/parallel_for.h"
#include "framework/render/rasterizer.h"

namespace ccgs::render {

void RenderField(const sdk::GaussianField& field, const sdk::Camera& camera, sdk::Image<float>* rgb,
                 sdk::LabelImage* labels, float alpha_threshold, const std::array<float, 3>& background) {
  const int w = camera.width, h = camera.height;
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  const int k = static_cast<int>(field.class_labels.size());
  const int d = field.identity_dim;
  const bool segment = labels && k > 0 && !field.identity.empty() &&
                       field.classifier_weights.size() == static_cast<std::size_t>(k) * d &&
                       field.classifier_bias.size() == static_cast<std::size_t>(k);
  std::vector<float> color(pixels * 3), features(segment ? pixels * d : 0), alpha(pixels);
  RenderOutputs outputs;
  outputs.color = color.data();
  outputs.features = segment ? features.data() : nullptr;
  outputs.alpha = alpha.data();
  ForwardState state;
  RenderOptions options;
  options.background = background;
  Forward(core::Device{}, RenderCamera::FromSdk(camera), ViewOf(field), options, outputs, &state);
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

}  // namespace ccgs::render
