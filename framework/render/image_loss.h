// The image loss of Gaussian splatting, L = (1 - lambda) mean|x - y| + lambda (1 - SSIM(x, y)),
// with its gradient w.r.t. the rendered image x, on either back end (CPU threaded, CUDA) from the
// one per-element body in image_loss_impl.h. The SSIM metric (eval) is this op with lambda = 1.
#pragma once

#include <cstdint>

#include "ccgs/sdk/types.h"
#include "framework/core/device.h"
#include "framework/render/device_array.h"
#include "framework/render/image_loss_impl.h"

namespace ccgs::render {

// Scratch planes reused across calls (no allocation in steady state), in the device's memory.
struct ImageLossWorkspace {
  explicit ImageLossWorkspace(core::Device device = {}) : moments(device), temp(device), blurred(device) {}
  DeviceArray<float> moments, temp, blurred;
};

// Sums the loss adds to (so that the back end need not synchronise): divide by in.count() for
// the means mean|x - y| and mean SSIM.
struct ImageLossSums {
  double abs_difference = 0;
  double ssim = 0;
};

// The inputs for two host images of one shape (checked; the message names `what`).
ImageLossInputs ImageLossInputsOf(const sdk::ImageView<float>& rendered, const sdk::ImageView<float>& target,
                                  const char* what);

// Every pointer of `in`, `grad` ([H, W, C], overwritten; null = loss only) and `sums` (added to)
// is in the memory of `device`. With lambda 0 SSIM is not computed and sums->ssim is not touched.
void ImageLoss(core::Device device, const ImageLossInputs& in, float lambda, float* grad, ImageLossSums* sums,
               ImageLossWorkspace* workspace);

#if defined(CCGS_RENDER_CUDA)
void ImageLossCuda(core::Device device, const ImageLossInputs& in, float lambda, float* grad, ImageLossSums* sums,
                   ImageLossWorkspace* workspace);
#endif

}  // namespace ccgs::render
