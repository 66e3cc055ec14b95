// Per-element maths of the image loss L = (1 - lambda) mean|x - y| + lambda (1 - SSIM(x, y)) and its
// gradient, one body for the CPU and CUDA back ends (image_loss.h), which the SSIM metric uses too.
// SSIM: an 11x11 Gaussian window (sigma 1.5) applied as two
// 1D passes with zero padding, C1 = 0.01^2, C2 = 0.03^2 (images in [0, 1]), as in 3DGS.
//
// SSIM of a pixel depends on five blurred moments of the two images: mx, my, E[x^2], E[y^2], E[xy].
// Its gradient w.r.t. image x at a pixel is the window applied (the window is symmetric, so the
// blur is its own adjoint) to the per-pixel partials w.r.t. mx, E[x^2] and E[xy]:
//   d/dx = blur(d_mx) + 2 x blur(d_exx) + y blur(d_exy).
#pragma once

#include <cstdint>

#include "framework/core/host_device.h"

namespace ccgs::render {

inline constexpr int kSsimRadius = 5;  // window 2 * 5 + 1 = 11 taps
inline constexpr float kSsimC1 = 0.01f * 0.01f;
inline constexpr float kSsimC2 = 0.03f * 0.03f;
// Planes of blurred moments the loss keeps per channel: mx, my, E[x^2], E[y^2], E[xy].
inline constexpr int kSsimMoments = 5;
// Planes of partials per channel: d/d mx, d/d E[x^2], d/d E[xy].
inline constexpr int kSsimPartials = 3;

// Tap `k` (-5..5) of the normalised 1D Gaussian window (sigma 1.5), exp(-k^2 / 4.5) / sum.
CCGS_INLINE float SsimTap(int k) {
  constexpr float taps[2 * kSsimRadius + 1] = {
      1.028380084e-03f, 7.598758135e-03f, 3.600077213e-02f, 1.093606895e-01f, 2.130055377e-01f, 2.660117249e-01f,
      2.130055377e-01f, 1.093606895e-01f, 3.600077213e-02f, 7.598758135e-03f, 1.028380084e-03f};
  return taps[k + kSsimRadius];
}

// The window at position i of a line of n values `stride` apart (zero outside 0..n-1): a row with
// stride 1, a column of a w-wide plane with stride w. The tap loop has fixed bounds so that it
// unrolls with constant taps; out-of-line taps add nothing.
CCGS_INLINE float BlurAt(const float* line, int n, int i, long long stride) {
  float acc = 0.f;
#if defined(__CUDACC__)
#pragma unroll
#endif
  for (int k = -kSsimRadius; k <= kSsimRadius; ++k) {
    const int j = i + k;
    if (j >= 0 && j < n) acc += SsimTap(k) * line[j * stride];
  }
  return acc;
}

struct SsimPixel {
  float ssim;   // SSIM of the pixel
  float d_mx;   // partial derivatives w.r.t. the blurred moments of x (y held fixed)
  float d_exx;
  float d_exy;
};

// SSIM of one pixel from its blurred moments, with its partials.
CCGS_INLINE SsimPixel SsimFromMoments(float mx, float my, float exx, float eyy, float exy) {
  const float a1 = 2.f * mx * my + kSsimC1;
  const float a2 = 2.f * (exy - mx * my) + kSsimC2;
  const float b1 = mx * mx + my * my + kSsimC1;
  const float b2 = exx - mx * mx + eyy - my * my + kSsimC2;
  const float inv = 1.f / (b1 * b2);
  SsimPixel p;
  p.ssim = a1 * a2 * inv;
  p.d_mx = 2.f * my * (a2 - a1) * inv - p.ssim * 2.f * mx * (b2 - b1) * inv;
  p.d_exx = -p.ssim / b2;
  p.d_exy = 2.f * a1 * inv;
  return p;
}

// d SSIM-sum / d x at a pixel from the blurred partials there (see the header comment).
CCGS_INLINE float SsimGradientAt(float x, float y, float back_mx, float back_exx, float back_exy) {
  return back_mx + 2.f * x * back_exx + y * back_exy;
}

// What the image loss reads: the rendered image and the target, [H, W, C] each, channels innermost.
// The target is floats in [0, 1] or bytes (0..255, read as byte / 255); exactly one is set.
struct ImageLossInputs {
  int width = 0;
  int height = 0;
  int channels = 3;
  const float* rendered = nullptr;
  const float* target = nullptr;
  const std::uint8_t* target_bytes = nullptr;

  CCGS_INLINE long long count() const { return static_cast<long long>(width) * height * channels; }
  CCGS_INLINE float Target(long long i) const {
    return target ? target[i] : static_cast<float>(target_bytes[i]) * (1.f / 255.f);
  }
};

// Plane of moment m (0..4) or partial of channel c in the op's plane-major scratch.
CCGS_INLINE long long LossPlane(const ImageLossInputs& in, int m, int c) {
  return (static_cast<long long>(m) * in.channels + c) * in.width * in.height;
}

// Element i (pixel * C + channel): writes x, y, x^2, y^2, xy into the five moment planes.
CCGS_INLINE void WriteMomentsAt(const ImageLossInputs& in, long long i, float* moments) {
  const long long pixel = i / in.channels;
  const int c = static_cast<int>(i % in.channels);
  const float x = in.rendered[i], y = in.Target(i);
  moments[LossPlane(in, 0, c) + pixel] = x;
  moments[LossPlane(in, 1, c) + pixel] = y;
  moments[LossPlane(in, 2, c) + pixel] = x * x;
  moments[LossPlane(in, 3, c) + pixel] = y * y;
  moments[LossPlane(in, 4, c) + pixel] = x * y;
}

// Element i: SSIM from the blurred moments; writes the partials scaled by `scale` into the three
// partial planes of `partials` (a buffer other than `blurred`).
CCGS_INLINE float WriteSsimPartialsAt(const ImageLossInputs& in, long long i, const float* blurred, float scale,
                                      float* partials) {
  const long long pixel = i / in.channels;
  const int c = static_cast<int>(i % in.channels);
  const SsimPixel p = SsimFromMoments(blurred[LossPlane(in, 0, c) + pixel], blurred[LossPlane(in, 1, c) + pixel],
                                      blurred[LossPlane(in, 2, c) + pixel], blurred[LossPlane(in, 3, c) + pixel],
                                      blurred[LossPlane(in, 4, c) + pixel]);
  partials[LossPlane(in, 0, c) + pixel] = scale * p.d_mx;
  partials[LossPlane(in, 1, c) + pixel] = scale * p.d_exx;
  partials[LossPlane(in, 2, c) + pixel] = scale * p.d_exy;
  return p.ssim;
}

// Element i: |x - y|, and dL/dx into grad (when not null). `back` holds the blurred partials
// (null when lambda is 0); l1_scale = (1 - lambda) / count, ssim_scale = lambda.
CCGS_INLINE float WriteImageLossGradientAt(const ImageLossInputs& in, long long i, const float* back, float l1_scale,
                                           float ssim_scale, float* grad) {
  const float x = in.rendered[i], y = in.Target(i);
  const float d = x - y;
  if (grad) {
    float g = d > 0.f ? l1_scale : (d < 0.f ? -l1_scale : 0.f);
    if (back) {
      const long long pixel = i / in.channels;
      const int c = static_cast<int>(i % in.channels);
      g -= ssim_scale * SsimGradientAt(x, y, back[LossPlane(in, 0, c) + pixel], back[LossPlane(in, 1, c) + pixel],
                                       back[LossPlane(in, 2, c) + pixel]);
    }
    grad[i] = g;
  }
  return d < 0.f ? -d : d;
}

}  // namespace ccgs::render
