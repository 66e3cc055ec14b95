// Per-pixel blending maths shared by the CPU and CUDA back ends: the standard 3DGS rules (alpha
// clamped at 0.99, contributions below 1/255 skipped, a pixel stops once its transmittance would
// fall below 1e-4) and the backward of one Gaussian's alpha at one pixel.
#pragma once

#include <cstdint>
#include <cstring>
#include <type_traits>

#include "framework/render/math_impl.h"

namespace ccgs::render {

inline constexpr float kMaxAlpha = 0.99f;
inline constexpr float kMinAlpha = 1.0f / 255.0f;
inline constexpr float kMinTransmittance = 1e-4f;

// The Mahalanobis falloff exponent sigma = 0.5 d^T Q d of a Gaussian at pixel (px, py),
// d = mean2d - pixel.
template <typename T>
CCGS_INLINE T GaussianSigma(const Vec2<T>& mean2d, const Sym2<T>& conic, T px, T py) {
  const T dx = mean2d.x - px, dy = mean2d.y - py;
  return T(0.5) * (conic.a * dx * dx + conic.c * dy * dy) + conic.b * dx * dy;
}

// exp(x) for the falloff, x <= 0. Host float: inline (Cody-Waite reduction, degree-6 Taylor
// polynomial, within 2 ulp of expf), so the CPU blend loops keep their registers instead of
// calling libm for every Gaussian-pixel pair; device code and double use Exp.
template <typename T>
CCGS_INLINE T FalloffExp(T x) {
#if !defined(__CUDA_ARCH__)
  if constexpr (std::is_same_v<T, float>) {
    x = x > -87.0f ? x : -87.0f;  // below, exp underflows to where every alpha test fails anyway
    const float kMagic = 12582912.0f;                    // 1.5 * 2^23: adding rounds to an integer
    const float n = (x * 1.44269504f + kMagic) - kMagic;  // round(x / ln 2)
    const float r = (x - n * 0.693145752f) - n * 1.42860677e-6f;  // ln 2 split hi + lo
    float p = 1.0f / 720.0f;
    p = p * r + 1.0f / 120.0f;
    p = p * r + 1.0f / 24.0f;
    p = p * r + 1.0f / 6.0f;
    p = p * r + 0.5f;
    p = p * r + 1.0f;
    p = p * r + 1.0f;
    const std::int32_t bits = (static_cast<std::int32_t>(n) + 127) << 23;  // 2^n, n in [-126, 0]
    float scale;
    std::memcpy(&scale, &bits, sizeof(scale));
    return p * scale;
  }
#endif
  return Exp(x);
}

// The alpha for falloff exponent sigma. Returns false when the Gaussian is skipped at this pixel
// (the same test in forward and backward). *vis is the unclamped falloff exp(-sigma).
template <typename T>
CCGS_INLINE bool AlphaFromSigma(T opacity, T sigma, T* alpha, T* vis) {
  if (sigma < T(0)) return false;
  *vis = FalloffExp(-sigma);
  *alpha = Min(T(kMaxAlpha), opacity * *vis);
  return *alpha >= T(kMinAlpha);
}

// The alpha of a Gaussian (projected mean, conic, opacity) at pixel (px, py); see AlphaFromSigma.
template <typename T>
CCGS_INLINE bool GaussianAlpha(const Vec2<T>& mean2d, const Sym2<T>& conic, T opacity, T px, T py, T* alpha,
                               T* vis) {
  return AlphaFromSigma(opacity, GaussianSigma(mean2d, conic, px, py), alpha, vis);
}

// A falloff exponent beyond which AlphaFromSigma certainly skips (alpha < 1/255): a cheap
// pre-test that avoids the exp for most Gaussian-pixel pairs. Conservative by a margin, so it
// never changes which Gaussians contribute.
template <typename T>
CCGS_INLINE T SigmaCutoff(T opacity) {
  return opacity * T(255) > T(0.5) ? Log(opacity * T(255)) + T(1e-3) : T(-1);
}

// Adds the gradients w.r.t. the projected mean, conic and opacity given v_alpha, the gradient
// w.r.t. this Gaussian's alpha at pixel (px, py). Where alpha is clamped at 0.99 it does not
// depend on the parameters.
template <typename T>
CCGS_INLINE void GaussianAlphaBackward(const Vec2<T>& mean2d, const Sym2<T>& conic, T opacity, T px, T py, T vis,
                                       T v_alpha, Vec2<T>* v_mean2d, Sym2<T>* v_conic, T* v_opacity) {
  if (opacity * vis > T(kMaxAlpha)) return;
  const T dx = mean2d.x - px, dy = mean2d.y - py;
  *v_opacity += vis * v_alpha;
  const T v_sigma = -opacity * vis * v_alpha;
  v_conic->a += T(0.5) * dx * dx * v_sigma;
  v_conic->b += dx * dy * v_sigma;
  v_conic->c += T(0.5) * dy * dy * v_sigma;
  v_mean2d->x += (conic.a * dx + conic.b * dy) * v_sigma;
  v_mean2d->y += (conic.b * dx + conic.c * dy) * v_sigma;
}

// Running state of one pixel's back-to-front walk in the blend backward. Because the pixel's
// output gradient v_out is fixed, the per-channel "colour behind" recurrence of 3DGS collapses to
// one scalar: behind = sum_c accum_c v_out_c follows the same recurrence as each accum_c.
template <typename T>
struct BlendBackwardWalk {
  T trans;       // transmittance in front of the current Gaussian (recovered by division)
  T behind;      // sum over channels of (what the Gaussians behind add per unit transmittance) . v_out
  T last_alpha;  // alpha of the Gaussian just behind
  T last_dot;    // its channel values . v_out
};

// One step of the walk for a contributing Gaussian with `alpha` whose channel values dotted with
// the pixel's output gradient give `value_dot`. Returns the gradient w.r.t. its alpha (including
// the background and accumulated-alpha terms through T_final, whose gradient is v_t_final) and
// sets *weight to its blend weight alpha * T (the gradient of each channel value is
// weight * v_out_c).
template <typename T>
CCGS_INLINE T BlendStepBackward(BlendBackwardWalk<T>* walk, T alpha, T value_dot, T t_final, T v_t_final, T* weight) {
  const T inv_one_minus_alpha = T(1) / (T(1) - alpha);  // alpha <= 0.99
  walk->trans = walk->trans * inv_one_minus_alpha;
  *weight = alpha * walk->trans;
  walk->behind = walk->last_alpha * walk->last_dot + (T(1) - walk->last_alpha) * walk->behind;
  walk->last_alpha = alpha;
  walk->last_dot = value_dot;
  return walk->trans * (value_dot - walk->behind) - t_final * inv_one_minus_alpha * v_t_final;
}

// 3DGS's densification signal from the pixel-space mean gradient: 3DGS differentiates w.r.t.
// the mean in normalised device coordinates, which scales x by width/2 and y by height/2.
template <typename T>
CCGS_INLINE T ScreenGradientNorm(T v_mean2d_x, T v_mean2d_y, int width, int height) {
  const T gx = v_mean2d_x * T(0.5) * T(width);
  const T gy = v_mean2d_y * T(0.5) * T(height);
  return Sqrt(gx * gx + gy * gy);
}

}  // namespace ccgs::render
