// Per-element maths of the optimiser's segmentation losses, one body for the CPU back end and a
// CUDA back end (CCGS_HOST_DEVICE, raw pointers): the identity classifier's logits and the softmax
// cross-entropy with its gradient w.r.t. the logits (training_ops_impl.h builds on them).
#pragma once

#include "framework/core/host_device.h"
#include "framework/render/math_impl.h"

namespace ccgs::optim {

inline constexpr int kMaxClasses = 1024;  // classifier classes one sample may be scored against

// logits[k] = dot(weights[k, :], s) + bias[k].
template <typename T>
CCGS_INLINE void ClassifierLogits(const T* weights,  // [K, D]
                                  const T* bias,     // [K]
                                  const T* s,        // [D]
                                  int dim, int classes, T* logits /* [K] */) {
  for (int k = 0; k < classes; ++k) {
    T acc = bias[k];
    const T* w = weights + k * dim;
    for (int d = 0; d < dim; ++d) acc += w[d] * s[d];
    logits[k] = acc;
  }
}

// Cross-entropy of softmax(logits) against class `target`; overwrites logits with the gradient of
// the loss w.r.t. the logits (softmax - one_hot) and returns the loss.
template <typename T>
CCGS_INLINE T SoftmaxCrossEntropyInPlace(T* logits, int classes, int target) {
  T top = logits[0];
  for (int k = 1; k < classes; ++k) top = render::Max(top, logits[k]);
  T sum = T(0);
  for (int k = 0; k < classes; ++k) {
    logits[k] = render::Exp(logits[k] - top);
    sum += logits[k];
  }
  const T inv = T(1) / sum;
  T loss = T(0);
  for (int k = 0; k < classes; ++k) {
    logits[k] *= inv;
    if (k == target) loss = -render::Log(render::Max(logits[k], T(1e-30)));
  }
  logits[target] -= T(1);
  return loss;
}

}  // namespace ccgs::optim
