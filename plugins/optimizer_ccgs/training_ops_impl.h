// Per-element maths of the optimiser's training step, one body for the CPU and CUDA back ends
// (training_ops.h, loss_terms.cc): the identity cross-entropy of one sample, the plane distance
// loss of one Gaussian, the depth loss of one pixel, the densification statistics of one Gaussian, the L_3d sample index and the fused
// Adam update of one element of a parameter group.
#pragma once

#include <cstdint>

#include "framework/core/host_device.h"
#include "framework/render/adam_impl.h"
#include "framework/render/math_impl.h"
#include "framework/render/plane_impl.h"
#include "framework/render/rasterize_impl.h"
#include "plugins/optimizer_ccgs/losses_impl.h"

namespace ccgs::optim {

// The classifier and its gradients as the ops see them (memory of the device that runs the op).
struct ClassifierBuffers {
  int dim = 0;      // D
  int classes = 0;  // K
  const float* weights = nullptr;  // [K, D]
  const float* bias = nullptr;     // [K]
  float* v_weights = nullptr;      // [K, D] accumulated; may be null
  float* v_bias = nullptr;         // [K] accumulated; may be null
};

// One sample's cross-entropy of softmax(W s + b) against `target`: writes scale * dCE/dlogits into
// logit_grads[K] and scale * dCE/ds into v_s[D] (when not null). A negative target is ignored:
// both rows become 0 and the loss is 0. Returns the unscaled loss.
CCGS_INLINE float IdentityLossRow(const ClassifierBuffers& c, const float* s, int target, float scale,
                                  float* logit_grads, float* v_s) {
  if (target < 0) {
    for (int k = 0; k < c.classes; ++k) logit_grads[k] = 0.f;
    if (v_s)
      for (int d = 0; d < c.dim; ++d) v_s[d] = 0.f;
    return 0.f;
  }
  ClassifierLogits(c.weights, c.bias, s, c.dim, c.classes, logit_grads);
  const float loss = SoftmaxCrossEntropyInPlace(logit_grads, c.classes, target);
  for (int k = 0; k < c.classes; ++k) logit_grads[k] *= scale;
  if (v_s) {
    for (int d = 0; d < c.dim; ++d) v_s[d] = 0.f;
    for (int k = 0; k < c.classes; ++k) {
      const float g = logit_grads[k];
      const float* w = c.weights + k * c.dim;
      for (int d = 0; d < c.dim; ++d) v_s[d] += g * w[d];
    }
  }
  return loss;
}

// L_plane of Gaussian i: |n . (x - p)| when it has a plane (else 0); adds scale * d|.|/dx to
// v_means[3i..3i+2] (when not null).
CCGS_INLINE float PlaneLossAt(std::int64_t i, const float* means, const float* plane_points,
                              const float* plane_normals, const std::uint8_t* plane_valid, float scale,
                              float* v_means) {
  if (!plane_valid[i]) return 0.f;
  const render::Plane<float> plane{render::Load3(plane_points + i * 3), render::Load3(plane_normals + i * 3)};
  const float d = render::PointPlaneDistance(plane, render::Load3(means + i * 3));
  if (v_means && d != 0.f) {
    const float g = d > 0.f ? scale : -scale;
    for (int c = 0; c < 3; ++c) v_means[i * 3 + c] += g * plane_normals[i * 3 + c];
  }
  return render::Abs(d);
}

// The depth loss at pixel i: |D - z| between the rendered expected depth D = depth / alpha (the
// alpha-weighted camera z the rasteriser blends, over the pixel's accumulated alpha, floored at
// kMinDepthAlpha) and the frame's depth z, for a pixel with depth (z > 0; otherwise the loss and
// both gradients are 0). Writes scale * d|D - z|/d(depth) and /d(alpha) into v_depth[i] and
// v_alpha[i]; returns the unscaled loss.
inline constexpr float kMinDepthAlpha = 0.01f;

template <typename T>
CCGS_INLINE T DepthLossAt(std::int64_t i, const T* depth, const T* alpha, const float* target, T scale, T* v_depth,
                          T* v_alpha) {
  const T z = static_cast<T>(target[i]);
  if (!(z > T(0))) {
    v_depth[i] = T(0);
    v_alpha[i] = T(0);
    return T(0);
  }
  const T a = alpha[i];
  const bool floored = a < T(kMinDepthAlpha);
  const T inv = T(1) / (floored ? T(kMinDepthAlpha) : a);
  const T expected = depth[i] * inv;
  const T r = expected - z;
  const T g = r > T(0) ? scale : (r < T(0) ? -scale : T(0));
  v_depth[i] = g * inv;
  v_alpha[i] = floored ? T(0) : -g * expected * inv;
  return render::Abs(r);
}

// Densification statistics of Gaussian i after a view: the NDC-scaled screen gradient norm and a
// visibility count when it was drawn, and its largest screen radius.
CCGS_INLINE void AccumulateScreenGradientAt(std::int64_t i, const std::int32_t* radii, const float* v_means2d,
                                            int width, int height, float* grad_accum, float* grad_count,
                                            float* max_radii) {
  const std::int32_t r = radii[i];
  if (r <= 0) return;
  grad_accum[i] += render::ScreenGradientNorm(v_means2d[i * 2], v_means2d[i * 2 + 1], width, height);
  grad_count[i] += 1.f;
  const float radius = static_cast<float>(r);
  if (radius > max_radii[i]) max_radii[i] = radius;
}

// Sample j of an L_3d draw with `seed`: an index in [0, count) (splitmix64 of seed and j), the
// same on every back end.
CCGS_INLINE std::int64_t RandomIndex(std::uint64_t seed, std::int64_t j, std::int64_t count) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * static_cast<std::uint64_t>(j + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<std::int64_t>(z % static_cast<std::uint64_t>(count));
}

// Sample j of `samples` drawn from `count` candidates: random draws, or every candidate once in
// order when as many samples as candidates are asked for.
CCGS_INLINE std::int64_t SampleIndex(std::uint64_t seed, std::int64_t j, std::int64_t samples, std::int64_t count) {
  return samples == count ? j : RandomIndex(seed, j, count);
}

// One parameter group of the fused Adam step. Elements come in rows of `row_stride`; only the first
// `row_active` of each row are updated (SH coefficients above the active degree stay as they are),
// and of those the first `row_primary` use `primary`, the rest `secondary` (the SH DC rate and the
// rest). A flat array is stride 1, active 1, primary 1.
struct AdamGroup {
  float* param = nullptr;
  float* m = nullptr;
  float* v = nullptr;
  const float* grad = nullptr;
  std::int64_t count = 0;  // elements
  int row_stride = 1;
  int row_active = 1;
  int row_primary = 1;
  render::AdamStep<float> primary{};
  render::AdamStep<float> secondary{};
};

CCGS_INLINE void AdamGroupUpdateAt(const AdamGroup& g, std::int64_t e) {
  const int within = static_cast<int>(e % g.row_stride);
  if (within >= g.row_active) return;
  render::AdamUpdate(within < g.row_primary ? g.primary : g.secondary, g.grad[e], g.param + e, g.m + e, g.v + e);
}

}  // namespace ccgs::optim
