// CUDA kernel of AdamUpdateArray: one thread per element, the adam_impl.h body.
#include <cuda_runtime.h>

#include "framework/core/check.h"
#include "framework/render/adam.h"

namespace ccgs::render {
namespace {

__global__ void AdamKernel(AdamStep<float> step, const float* grad, float* param, float* m, float* v,
                           std::int64_t n) {
  const std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < n) AdamUpdate(step, grad[i], param + i, m + i, v + i);
}

}  // namespace

void AdamUpdateArrayCuda(core::Device device, const AdamStep<float>& step, const float* grad, float* param, float* m,
                         float* v, std::int64_t n) {
  const cudaError_t set = cudaSetDevice(device.index);
  CCGS_CHECK(set == cudaSuccess, "AdamUpdateArray: " << cudaGetErrorString(set));
  const int threads = 256;
  AdamKernel<<<static_cast<unsigned>((n + threads - 1) / threads), threads>>>(step, grad, param, m, v, n);
  const cudaError_t error = cudaGetLastError();
  CCGS_CHECK(error == cudaSuccess, "AdamUpdateArray: " << cudaGetErrorString(error));
}

}  // namespace ccgs::render
