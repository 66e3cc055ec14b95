// The Adam update of one parameter element, one body for the CPU and CUDA optimisers (the same
// arithmetic as torch.optim.Adam, which the 3DGS learning rates are tuned for).
#pragma once

#include <cstdint>

#include "framework/render/math_impl.h"

namespace ccgs::render {

// Per-step constants of an Adam update: the learning rate and the bias corrections 1 - beta^t.
template <typename T>
struct AdamStep {
  T lr;
  T beta1, beta2, eps;
  T bias_correction1, bias_correction2;
};

// Constants for update number `step` (counted from 1). 3DGS uses beta1 0.9, beta2 0.999, eps 1e-15.
template <typename T>
CCGS_INLINE AdamStep<T> MakeAdamStep(T lr, std::int64_t step, T beta1 = T(0.9), T beta2 = T(0.999),
                                     T eps = T(1e-15)) {
  T p1 = T(1), p2 = T(1);
  // beta^t by squaring (no pow on the device path).
  T b1 = beta1, b2 = beta2;
  for (std::int64_t e = step; e > 0; e >>= 1) {
    if (e & 1) {
      p1 *= b1;
      p2 *= b2;
    }
    b1 *= b1;
    b2 *= b2;
  }
  return {lr, beta1, beta2, eps, T(1) - p1, T(1) - p2};
}

// One element: m and v are the running first and second moments (start at 0).
template <typename T>
CCGS_INLINE void AdamUpdate(const AdamStep<T>& s, T grad, T* param, T* m, T* v) {
  *m = s.beta1 * *m + (T(1) - s.beta1) * grad;
  *v = s.beta2 * *v + (T(1) - s.beta2) * grad * grad;
  const T denom = Sqrt(*v / s.bias_correction2) + s.eps;
  *param -= s.lr / s.bias_correction1 * *m / denom;
}

}  // namespace ccgs::render
