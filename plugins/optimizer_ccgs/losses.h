// The optimiser's losses as host calls, each with its gradient: the image loss (L1 + D-SSIM), the
// identity cross-entropy used for L_2d (rendered features against the consistent masks) and L_3d
// (each Gaussian's identity against its P^s label), both through one linear classifier. They run
// the CPU back end of the training ops (training_ops.h), which the trainer calls on its device.
#pragma once

#include <cstdint>
#include <vector>

#include "ccgs/sdk/types.h"
#include "plugins/optimizer_ccgs/training_ops_impl.h"

namespace ccgs::optim {

struct ImageLoss {
  double l1 = 0;
  double ssim = 0;   // mean SSIM (D-SSIM = 1 - ssim)
  double total = 0;  // (1 - lambda) l1 + lambda (1 - ssim)
};

// L_img of `rendered` against `target` (same shape, [0, 1]); `grad` (resized) receives
// d total / d rendered when not null.
ImageLoss ImageLossAndGradient(const sdk::ImageView<float>& rendered, const sdk::ImageView<float>& target,
                               double lambda_dssim, std::vector<float>* grad);

// The identity classifier: K classes over D-dimensional encodings; class k is object class_labels[k].
struct Classifier {
  int dim = 0;
  int classes = 0;
  std::vector<float> weights;  // [K, D]
  std::vector<float> bias;     // [K]

  // The ops' view of these host arrays (checks their sizes), with gradient targets.
  ClassifierBuffers Buffers(float* v_weights = nullptr, float* v_bias = nullptr) const;
};

// Mean cross-entropy of softmax(classifier(features[i])) against targets[i] over the samples whose
// target is >= 0 (a negative target is ignored). Gradients of weight * mean: v_features ([count, D],
// overwritten, 0 for ignored samples; may be null), v_weights and v_bias (accumulated; may be null).
// Returns the unweighted mean (0 when no sample counts); *counted receives the number of samples.
double IdentityCrossEntropy(const float* features /* [count, D] */, std::int64_t count,
                            const std::int32_t* targets /* [count] */, const Classifier& classifier,
                            double weight, float* v_features, float* v_weights, float* v_bias,
                            std::int64_t* counted = nullptr);

}  // namespace ccgs::optim
