// Adam over whole parameter arrays on either back end (CPU threaded, CUDA one thread per element),
// from the one per-element body in adam_impl.h: the optimiser's fused update step.
#pragma once

#include <cstdint>

#include "framework/core/device.h"
#include "framework/render/adam_impl.h"

namespace ccgs::render {

// param, m, v and grad are [n] arrays in the memory of `device`; m and v start at 0.
void AdamUpdateArray(core::Device device, const AdamStep<float>& step, const float* grad, float* param, float* m,
                     float* v, std::int64_t n);

}  // namespace ccgs::render
