#include "framework/render/adam.h"

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"

namespace ccgs::render {

#if defined(CCGS_RENDER_CUDA)
void AdamUpdateArrayCuda(core::Device device, const AdamStep<float>& step, const float* grad, float* param, float* m,
                         float* v, std::int64_t n);
#endif

void AdamUpdateArray(core::Device device, const AdamStep<float>& step, const float* grad, float* param, float* m,
                     float* v, std::int64_t n) {
  if (n <= 0) return;
  CCGS_CHECK(grad && param && m && v, "AdamUpdateArray: null array");
  if (device.is_cuda()) {
#if defined(CCGS_RENDER_CUDA)
    AdamUpdateArrayCuda(device, step, grad, param, m, v, n);
    return;
#else
    CCGS_THROW("AdamUpdateArray: device " << device.ToString() << " requested but this build has no CUDA back end");
#endif
  }
  core::ParallelForRange(n, 4096, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) AdamUpdate(step, grad[i], param + i, m + i, v + i);
  });
}

}  // namespace ccgs::render
